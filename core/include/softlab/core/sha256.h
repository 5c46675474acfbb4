#pragma once
// SHA-256 (FIPS 180-4) of bytes and files: material.json records the digest of
// every data file it was fitted to, so a result can be traced to its inputs.

#include <string>

namespace softlab {

/// Lower-case hex SHA-256 of `bytes`.
std::string Sha256Hex(const std::string& bytes);

/// SHA-256 of a file's contents; InputError if it cannot be read.
std::string Sha256OfFile(const std::string& path);

}  // namespace softlab
