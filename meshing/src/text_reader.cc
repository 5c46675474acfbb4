#include "text_reader.h"

#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>

#include "softlab/core/error.h"
#include "softlab/core/io.h"

namespace softlab {

void RequireNonEmpty(const std::string& bytes, const std::string& path) {
  if (bytes.empty()) throw InputError(Located(path, 0, "file is empty"));
}

bool LineReader::Next(std::vector<std::string>* tokens) {
  std::string line;
  while (std::getline(stream_, line)) {
    ++line_number_;
    if (line_number_ == 1 && line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.erase(hash);
    std::istringstream words(line);
    tokens->clear();
    std::string word;
    while (words >> word) tokens->push_back(word);
    if (!tokens->empty()) return true;
  }
  return false;
}

double LineReader::ParseNumber(const std::string& token, const char* what) const {
  char* end = nullptr;
  const double value = std::strtod(token.c_str(), &end);
  if (end == token.c_str() || *end != '\0') Fail(std::string(what) + " '" + token + "' is not a number");
  return value;
}

long LineReader::ParseInteger(const std::string& token, const char* what) const {
  char* end = nullptr;
  errno = 0;
  const long value = std::strtol(token.c_str(), &end, 10);
  if (end == token.c_str() || *end != '\0' || errno == ERANGE) {
    Fail(std::string(what) + " '" + token + "' is not a whole number");
  }
  return value;
}

void LineReader::Fail(const std::string& what) const {
  throw InputError(Located(path_, line_number_, what));
}

}  // namespace softlab
