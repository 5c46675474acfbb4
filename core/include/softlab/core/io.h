#pragma once
// File output that never leaves a partial file: content goes to a temporary file
// beside the target, is flushed, then renamed over it. Used by every writer in
// the project (CSV, JSON, PNG). Also the small CSV/number formatting helpers
// that keep written files identical across runs.

#include <cstddef>
#include <string>
#include <vector>

namespace softlab {

/// Writes `content` to `path` atomically (temporary file in the same folder,
/// then rename). Throws InputError "cannot write 'path': reason" on failure;
/// the target is then untouched and no temporary file is left.
void WriteFileAtomic(const std::string& path, const std::string& content);

/// The whole file as bytes; InputError "cannot read 'path': reason".
std::string ReadFileBytes(const std::string& path);

/// Asks the kernel to back [data, data + bytes) with 2 MB pages where it can
/// (madvise MADV_HUGEPAGE on the whole 2 MB pages inside it), before the
/// memory is first touched: a 100 MB buffer then takes 50 page faults, not
/// 25,000. A hint only; nothing happens for small buffers or where the kernel
/// declines.
void PreferHugePages(const void* data, size_t bytes);

/// Checks, before long work starts, that `path` can be created: its folder
/// exists and is writable. Throws InputError like WriteFileAtomic.
void CheckWritable(const std::string& path);

/// Creates a folder and its parents (like mkdir -p); throws InputError on failure.
void MakeDirectories(const std::string& path);

/// Joins folder and file name with one '/'.
std::string JoinPath(const std::string& folder, const std::string& name);

/// True if `path` names an existing regular file.
bool FileExists(const std::string& path);

/// ASCII lower case (file extensions, format and column names).
std::string AsciiLower(std::string text);

/// Shortest text that reads back to the same double ("%.17g" trimmed): the
/// format of every number softlab writes, so files are byte-identical per run.
std::string FormatNumber(double value);
/// FormatNumber's text appended to `out`, without a string of its own.
void AppendNumber(double value, std::string* out);

/// One CSV table: a header and rows of cells, joined with ',' and '\n'.
struct CsvTable {
  std::vector<std::string> header;          // column names, with unit suffixes
  std::vector<std::vector<std::string>> rows;  // #rows by #header cells
  std::string ToString() const;
};

}  // namespace softlab
