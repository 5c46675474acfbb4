#pragma once
// Private to meshing/: whole-file reading and a line tokenizer with line
// numbers, shared by the surface and tet-mesh readers so they report errors
// the same way ("path:line: what").

#include <Eigen/Core>
#include <string>
#include <sstream>
#include <vector>

namespace softlab {

/// A #rows by Columns matrix from row-major values (values.size() / Columns rows).
template <int Columns, typename Scalar>
Eigen::Matrix<Scalar, Eigen::Dynamic, Columns> RowsFrom(const std::vector<Scalar>& values) {
  return Eigen::Map<const Eigen::Matrix<Scalar, Eigen::Dynamic, Columns, Eigen::RowMajor>>(
      values.data(), static_cast<Eigen::Index>(values.size() / Columns), Columns);
}


/// InputError "path: file is empty" if `bytes` is empty.
void RequireNonEmpty(const std::string& bytes, const std::string& path);

// Text lines with their numbers; '#' starts a comment.
class LineReader {
 public:
  LineReader(const std::string& path, const std::string& text) : path_(path), stream_(text) {}

  // Next non-empty line split into tokens; false at the end.
  bool Next(std::vector<std::string>* tokens);

  int line() const { return line_number_; }
  const std::string& path() const { return path_; }

  double ParseNumber(const std::string& token, const char* what) const;
  long ParseInteger(const std::string& token, const char* what) const;
  [[noreturn]] void Fail(const std::string& what) const;

 private:
  std::string path_;
  std::istringstream stream_;
  int line_number_{0};
};

}  // namespace softlab
