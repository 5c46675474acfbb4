#pragma once
// Error types shared by every module. The CLI maps them to exit codes:
// UsageError -> 2 (bad flags), InputError and SimulationError -> 1 (bad input or
// a failed run). Messages name the file (and line) and quote the bad value, so a
// user can act on them without a stack trace.

#include <stdexcept>
#include <string>

namespace softlab {

/// A command was called wrongly: unknown flag, missing argument. Exit code 2.
class UsageError : public std::runtime_error {
 public:
  explicit UsageError(const std::string& what) : std::runtime_error(what) {}
};

/// `text` on one line: control characters (bytes below 0x20 and 0x7f) as \xNN.
std::string OneLine(const std::string& text);

/// Input that cannot be used: a file, a value or a unit that is wrong. Exit code 1.
/// The message is one line, whatever bytes of the input it quotes.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& what) : std::runtime_error(OneLine(what)) {}
};

/// A simulation that blew up (NaN, inverted element, unbounded growth). Exit code 1.
class SimulationError : public std::runtime_error {
 public:
  explicit SimulationError(const std::string& what) : std::runtime_error(what) {}
};

/// "file:line: message" (line omitted when line <= 0), the one format for located errors.
std::string Located(const std::string& file, int line, const std::string& message);

}  // namespace softlab
