#include "softlab/core/error.h"

namespace softlab {

std::string Located(const std::string& file, int line, const std::string& message) {
  std::string out = file;
  if (line > 0) out += ":" + std::to_string(line);
  return out + ": " + message;
}

}  // namespace softlab
