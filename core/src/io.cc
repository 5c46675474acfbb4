#include "softlab/core/io.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cerrno>
#include <cmath>
#include <cstdint>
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

void PreferHugePages(const void* data, size_t bytes) {
  constexpr uintptr_t kHuge = uintptr_t{2} << 20;
  const uintptr_t start = (reinterpret_cast<uintptr_t>(data) + kHuge - 1) & ~(kHuge - 1);
  const uintptr_t end = (reinterpret_cast<uintptr_t>(data) + bytes) & ~(kHuge - 1);
  if (end > start) madvise(reinterpret_cast<void*>(start), end - start, MADV_HUGEPAGE);
}

std::string ReadFileBytes(const std::string& path) {
  // Read in place: one allocation of the file's size (more as it grows, for
  // a pipe or a file being written), no stream buffers between.
  const int fd = open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw InputError("cannot read '" + path + "': " + std::strerror(errno));
  struct stat info;
  const bool known = fstat(fd, &info) == 0;
  if (known && S_ISDIR(info.st_mode)) {
    close(fd);
    throw InputError("cannot read '" + path + "': " + std::strerror(EISDIR));
  }
  std::string content;
  const size_t expected = known && S_ISREG(info.st_mode) ? static_cast<size_t>(info.st_size) + 1 : 65536;
  content.reserve(expected);
  PreferHugePages(content.data(), content.capacity());
  content.resize(expected);
  size_t size = 0;
  for (;;) {
    if (size == content.size()) content.resize(2 * content.size());
    const ssize_t n = read(fd, &content[size], content.size() - size);
    if (n == 0) break;
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int error = errno;
      close(fd);
      throw InputError("cannot read '" + path + "': " + std::strerror(error));
    }
    size += static_cast<size_t>(n);
  }
  close(fd);
  content.resize(size);
  return content;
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

void AppendNumber(double value, std::string* out) {
  if (std::isnan(value)) {
    *out += "nan";
    return;
  }
  if (std::isinf(value)) {
    *out += value > 0 ? "inf" : "-inf";
    return;
  }
  // "%.Pg" with P the fewest significant digits, at least 6, that read back
  // exactly. std::to_chars's shortest form (d.ddde+XX) has the fewest digits
  // that read back, P*, and they are the closest P*-digit decimal to the
  // value: %.P*g's own digits, but beside a power of two, where the gap
  // below is half the gap above and %.P*g's rounding can leave the value's
  // interval, and for subnormal numbers. There P is found by trying; elsewhere the shortest digits are
  // laid out as %.Pg would (fixed when -4 <= exponent < P, its trailing zeros
  // dropped; they have none) with P = max(P*, 6).
  char buffer[40];
  const char* end = std::to_chars(buffer, buffer + sizeof(buffer), value, std::chars_format::scientific).ptr;
  uint64_t bits;
  std::memcpy(&bits, &value, sizeof(bits));
  const bool power_of_two = (bits & ((uint64_t{1} << 52) - 1)) == 0;
  const bool subnormal = (bits & (uint64_t{0x7ff} << 52)) == 0;  // wide intervals: fewer digits than %.6g's
  if ((power_of_two || subnormal) && value != 0) {
    int digits = 0;
    for (const char* c = buffer; c < end && *c != 'e'; ++c) digits += *c >= '0' && *c <= '9';
    for (int precision = std::max(digits, 6); precision <= 17; ++precision) {
      end = std::to_chars(buffer, buffer + sizeof(buffer), value, std::chars_format::general, precision).ptr;
      double back = 0;
      std::from_chars(buffer, end, back);
      if (back == value) break;
    }
    out->append(buffer, static_cast<size_t>(end - buffer));
    return;
  }
  const char* c = buffer;
  const bool negative = *c == '-';
  c += negative;
  char digits[20];
  int count = 0;
  for (; *c != 'e'; ++c) {
    if (*c != '.') digits[count++] = *c;
  }
  int exponent = 0;  // to_chars writes no terminator: read to `end`
  std::from_chars(c + 1 + (c[1] == '+'), end, exponent);
  if (exponent < -4 || exponent >= std::max(count, 6)) {  // as %e writes it
    out->append(buffer, static_cast<size_t>(end - buffer));
    return;
  }
  if (negative) *out += '-';
  if (exponent < 0) {
    *out += "0.";
    out->append(static_cast<size_t>(-exponent - 1), '0');
    out->append(digits, static_cast<size_t>(count));
    return;
  }
  const int whole = exponent + 1;
  out->append(digits, static_cast<size_t>(std::min(count, whole)));
  if (count < whole) out->append(static_cast<size_t>(whole - count), '0');
  if (count > whole) {
    *out += '.';
    out->append(digits + whole, static_cast<size_t>(count - whole));
  }
}

std::string FormatNumber(double value) {
  std::string text;
  AppendNumber(value, &text);
  return text;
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
