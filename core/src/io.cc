#include "softlab/core/io.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include "softlab/core/error.h"

namespace softlab {
namespace {

std::string FolderOf(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

std::string CannotWrite(const std::string& path, const std::string& reason) {
  return "cannot write '" + path + "': " + reason;
}

}  // namespace

std::string ReadFileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot read '" + path + "': " + std::strerror(errno));
  std::stringstream content;
  content << in.rdbuf();
  return content.str();
}

void CheckWritable(const std::string& path) {
  if (path.empty()) throw InputError("cannot write '': empty file name");
  struct stat info;
  if (stat(path.c_str(), &info) == 0 && S_ISDIR(info.st_mode)) {
    throw InputError(CannotWrite(path, "it is a folder"));
  }
  const std::string folder = FolderOf(path);
  if (stat(folder.c_str(), &info) != 0) {
    throw InputError(CannotWrite(path, "folder '" + folder + "' does not exist"));
  }
  if (!S_ISDIR(info.st_mode)) {
    throw InputError(CannotWrite(path, "'" + folder + "' is not a folder"));
  }
  if (access(folder.c_str(), W_OK) != 0) {
    throw InputError(CannotWrite(path, "folder '" + folder + "' is not writable"));
  }
}

void WriteFileAtomic(const std::string& path, const std::string& content) {
  CheckWritable(path);
  const std::string temporary = path + ".tmp." + std::to_string(getpid());
  FILE* file = std::fopen(temporary.c_str(), "wb");
  if (file == nullptr) throw InputError(CannotWrite(path, std::strerror(errno)));
  const size_t written = std::fwrite(content.data(), 1, content.size(), file);
  const bool flushed = std::fflush(file) == 0 && fsync(fileno(file)) == 0;
  const int saved_errno = errno;
  const bool closed = std::fclose(file) == 0;
  if (written != content.size() || !flushed || !closed) {
    std::remove(temporary.c_str());
    throw InputError(CannotWrite(path, std::strerror(saved_errno ? saved_errno : EIO)));
  }
  if (std::rename(temporary.c_str(), path.c_str()) != 0) {
    const int rename_errno = errno;
    std::remove(temporary.c_str());
    throw InputError(CannotWrite(path, std::strerror(rename_errno)));
  }
}

bool FileExists(const std::string& path) {
  struct stat info;
  return stat(path.c_str(), &info) == 0 && S_ISREG(info.st_mode);
}

void MakeDirectories(const std::string& path) {
  if (path.empty()) return;
  std::string partial;
  size_t start = 0;
  while (start <= path.size()) {
    size_t slash = path.find('/', start);
    if (slash == std::string::npos) slash = path.size();
    partial = path.substr(0, slash);
    start = slash + 1;
    if (partial.empty()) continue;
    struct stat info;
    if (stat(partial.c_str(), &info) == 0) {
      if (!S_ISDIR(info.st_mode)) {
        throw InputError("cannot create folder '" + path + "': '" + partial + "' is a file");
      }
      continue;
    }
    if (mkdir(partial.c_str(), 0755) != 0 && errno != EEXIST) {
      throw InputError("cannot create folder '" + path + "': " + std::strerror(errno));
    }
  }
}

std::string JoinPath(const std::string& folder, const std::string& name) {
  if (folder.empty()) return name;
  if (folder.back() == '/') return folder + name;
  return folder + "/" + name;
}

std::string AsciiLower(std::string text) {
  for (char& c : text) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return text;
}

std::string FormatNumber(double value) {
  if (std::isnan(value)) return "nan";
  // Fewest digits that read back exactly.
  char buffer[32];
  for (int precision = 6; precision <= 17; ++precision) {
    std::snprintf(buffer, sizeof(buffer), "%.*g", precision, value);
    if (std::strtod(buffer, nullptr) == value) break;
  }
  return buffer;
}

std::string CsvTable::ToString() const {
  std::string out;
  auto append_row = [&out](const std::vector<std::string>& cells) {
    for (size_t i = 0; i < cells.size(); ++i) {
      if (i > 0) out += ',';
      out += cells[i];
    }
    out += '\n';
  };
  append_row(header);
  for (const auto& row : rows) append_row(row);
  return out;
}

}  // namespace softlab
