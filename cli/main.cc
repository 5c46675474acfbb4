// softlab: one executable, one subcommand per job. Exit codes: 0 success,
// 1 bad input or a failed run, 2 wrong usage. Errors are one line on stderr:
// "softlab: error: <file:line: what is wrong>".

#include "commands.h"

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  return softlab::RunSoftlab(args);
}
