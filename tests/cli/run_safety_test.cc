// A long run never loses work: `softlab evolve` killed with SIGKILL at
// random moments and resumed each time ends exactly where an uninterrupted
// run does; Ctrl-C (SIGINT) stops after a checkpoint and says how to go on;
// a write that fails (here: a file-size limit, as a full disk) is a clear
// error that leaves the last checkpoint whole.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "common/run_command.h"
#include "common/temp_folder.h"

namespace {

using softlab::testing::Outcome;
using softlab::testing::ReadText;
using softlab::testing::RunCommand;

// One scored gait period and no warm-up: what is tested is the run's
// checkpoints, not its gaits.
const std::vector<std::string> kEvolve = {"evolve", "--robot", "pneumatic", "--population", "12", "--elites", "2",
                                          "--seed", "3", "--threads", "2", "--periods", "1", "--warmup-periods", "0",
                                          "--quiet"};

// Starts softlab with `args`, its output to `log`; returns the pid.
pid_t Start(std::vector<std::string> args, const std::string& log) {
  args.insert(args.begin(), SOFTLAB_BIN);
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    dup2(fd, STDOUT_FILENO);
    dup2(fd, STDERR_FILENO);
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

// Waits for `pid`: its exit code, or 128 + the signal that ended it.
int Wait(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

// Whether `path` exists within `limit`, looked for every 10 ms.
bool AppearsWithin(const std::string& path, std::chrono::seconds limit) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (access(path.c_str(), F_OK) != 0) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

std::vector<std::string> With(std::vector<std::string> args, const std::vector<std::string>& more) {
  args.insert(args.end(), more.begin(), more.end());
  return args;
}

// The uninterrupted run of `generations` into folder/reference; its wall
// time in `*seconds` when given.
std::string Reference(const std::string& folder, int generations, double* seconds = nullptr) {
  const std::string dir = folder + "/reference";
  const auto start = std::chrono::steady_clock::now();
  const int code =
      Wait(Start(With(kEvolve, {"--generations", std::to_string(generations), "-o", dir}), folder + "/reference.log"));
  EXPECT_EQ(code, 0) << ReadText(folder + "/reference.log");
  if (seconds) *seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return dir;
}

TEST(RunSafetyTest, KilledAtRandomMomentsAndResumedEqualsAnUninterruptedRun) {
  const std::string folder = softlab::testing::MakeTempFolder("kill_test");
  double seconds = 0;
  const std::string reference = Reference(folder, 6, &seconds);
  const std::string dir = folder + "/killed", log = folder + "/killed.log";
  // The moments are random but the same in every run of the test, as
  // fractions of the whole run's time (so on any machine, and in the
  // sanitized build, five kills leave most of the run to do).
  std::mt19937 random(11);
  std::uniform_real_distribution<double> moment(0.05, 0.3);
  int kills = 0;
  for (int attempt = 0; attempt < 5; ++attempt) {
    const bool resume = !ReadText(dir + "/checkpoint.json").empty();
    std::vector<std::string> args = With(kEvolve, {"--generations", "6", "-o", dir});
    if (resume) args.push_back("--resume");
    const pid_t pid = Start(args, log);
    std::this_thread::sleep_for(std::chrono::duration<double>(moment(random) * seconds));
    kill(pid, SIGKILL);
    const int code = Wait(pid);
    kills += code == 128 + SIGKILL ? 1 : 0;
    ASSERT_TRUE(code == 128 + SIGKILL || code == 0) << code << "\n" << ReadText(log);
  }
  EXPECT_GE(kills, 3) << "most runs should have been killed mid-way";
  const bool resume = !ReadText(dir + "/checkpoint.json").empty();
  std::vector<std::string> args = With(kEvolve, {"--generations", "6", "-o", dir});
  if (resume) args.push_back("--resume");
  ASSERT_EQ(Wait(Start(args, log)), 0) << ReadText(log);
  for (const char* file : {"hall_of_fame.json", "best.json"}) {
    EXPECT_EQ(ReadText(dir + "/" + file), ReadText(reference + "/" + file)) << file;
  }
}

TEST(RunSafetyTest, CtrlCStopsAfterACheckpointAndSaysHowToResume) {
  const std::string folder = softlab::testing::MakeTempFolder("sigint_test");
  const std::string reference = Reference(folder, 6);
  const std::string dir = folder + "/stopped", log = folder + "/stopped.log";
  const pid_t pid = Start(With(kEvolve, {"--generations", "6", "-o", dir}), log);
  // The run is under way (its handler installed) once it has written its
  // first generation; a fixed delay is not enough on a loaded machine, where
  // an instrumented build may not yet have started.
  ASSERT_TRUE(AppearsWithin(dir + "/log.csv", std::chrono::seconds(300))) << ReadText(log);
  kill(pid, SIGINT);
  EXPECT_EQ(Wait(pid), 130) << ReadText(log);
  const std::string said = ReadText(log);
  EXPECT_NE(said.find("stopping after this generation's checkpoint"), std::string::npos) << said;
  EXPECT_NE(said.find("checkpointed; continue with the same command and --resume"), std::string::npos) << said;
  ASSERT_EQ(Wait(Start(With(kEvolve, {"--generations", "6", "--resume", "-o", dir}), log)), 0) << ReadText(log);
  EXPECT_EQ(ReadText(dir + "/hall_of_fame.json"), ReadText(reference + "/hall_of_fame.json"));
}

TEST(RunSafetyTest, AFailedWriteIsAClearErrorAndTheCheckpointStaysWhole) {
  const std::string folder = softlab::testing::MakeTempFolder("full_test");
  const std::string reference = Reference(folder, 3);
  const std::string dir = folder + "/full";
  std::string command = std::string(SOFTLAB_BIN);
  for (const std::string& a : kEvolve) command += " " + a;
  const Outcome first = RunCommand(command + " --generations 1 -o " + dir);
  ASSERT_EQ(first.exit_code, 0) << first.out;
  const std::string checkpoint = ReadText(dir + "/checkpoint.json");
  // Files may grow to 4 kB only (the checkpoint is bigger): writes fail with
  // EFBIG, as on a full disk, once SIGXFSZ is ignored.
  const Outcome full =
      RunCommand("bash -c 'trap \"\" XFSZ; ulimit -f 4; exec " + command + " --generations 3 --resume -o " + dir + "'");
  EXPECT_EQ(full.exit_code, 1) << full.out;
  EXPECT_NE(full.out.find("softlab: error: "), std::string::npos) << full.out;
  EXPECT_NE(full.out.find("checkpoint.json"), std::string::npos) << full.out;
  EXPECT_EQ(ReadText(dir + "/checkpoint.json"), checkpoint);  // untouched, still generation 1
  const Outcome resumed = RunCommand(command + " --generations 3 --resume -o " + dir);
  ASSERT_EQ(resumed.exit_code, 0) << resumed.out;
  EXPECT_EQ(ReadText(dir + "/hall_of_fame.json"), ReadText(reference + "/hall_of_fame.json"));
}

}  // namespace
