// What each softlab command loads: OpenCV (its image and video codecs, some
// 230 shared libraries) only to write an image or a video, Open MPI only for
// --mpi. Read from the dynamic loader's own account (LD_DEBUG=files), so a
// start-up that quietly regresses fails here.

#include <gtest/gtest.h>
#include <unistd.h>

#include <set>
#include <sstream>
#include <string>

#include "common/run_command.h"
#include "common/temp_folder.h"

namespace {

using softlab::testing::Outcome;
using softlab::testing::RunCommand;

struct Loads {
  Outcome run;
  std::set<std::string> files;  // every shared object the loader opened, by the name it was asked for
};

Loads Load(const std::string& arguments) {
  Loads loads{RunCommand("LD_DEBUG=files " + std::string(SOFTLAB_BIN) + " " + arguments), {}};
  std::istringstream lines(loads.run.out);
  for (std::string line; std::getline(lines, line);) {
    const size_t at = line.find("file=");
    if (at == std::string::npos) continue;
    const size_t end = line.find_first_of(" [;", at + 5);
    std::string file = line.substr(at + 5, end - at - 5);
    loads.files.insert(file.substr(file.rfind('/') + 1));
  }
  return loads;
}

bool Opened(const Loads& loads, const std::string& prefix) {
  for (const std::string& file : loads.files) {
    if (file.rfind(prefix, 0) == 0) return true;
  }
  return false;
}

std::string Command(const std::string& line) { return line.substr(0, line.find(' ')); }

TEST(LibrariesTest, CommandsThatDrawNothingLoadNeitherOpenCvNorMpi) {
  const std::string folder = softlab::testing::MakeTempFolder("libraries_test");
  const std::string robots = std::string(SOFTLAB_SOURCE_DIR) + "/data/robots";
  const std::string runs[] = {
      "--version",
      "--help",
      "mesh --help",
      "evolve --help",
      "replay --help",
      "mesh " + robots + "/caterpillar.obj --units mm --size 6mm -o " + folder + "/cat.vtk",
      "stretch --duration 50ms -o " + folder + "/curve.csv",
      "evolve --robot pneumatic --population 6 --elites 2 --generations 1 --threads 2 --quiet -o " + folder + "/run",
      "replay " + folder + "/run/best.json --periods 1 -o " + folder + "/trace.csv",
      "mocap info " + folder + "/trace.csv",
      "caterpillar-shape -o " + folder + "/shape.obj --robot-file " + folder + "/shape.json",
  };
  for (const std::string& run : runs) {
    const Loads loads = Load(run);
    ASSERT_EQ(loads.run.exit_code, 0) << run << "\n" << loads.run.out.substr(0, 2000);
    ASSERT_TRUE(Opened(loads, "libc.so")) << "LD_DEBUG=files told nothing for: " << run;
    EXPECT_FALSE(Opened(loads, "libopencv")) << "softlab " << run << " loads OpenCV";
    EXPECT_FALSE(Opened(loads, "libsoftlab_opencv")) << "softlab " << run << " opens the image plug-in";
    EXPECT_FALSE(Opened(loads, "libmpi")) << "softlab " << run << " loads Open MPI";
    EXPECT_FALSE(Opened(loads, "libsoftlab_mpi")) << "softlab " << run << " opens the MPI plug-in";
    EXPECT_LT(loads.files.size(), 60u) << "softlab " << Command(run) << " loads " << loads.files.size() << " libraries";
  }

  // The check itself: a video loads OpenCV, from the plug-in.
  const Loads video = Load("replay " + folder + "/run/best.json --periods 1 -o " + folder + "/trace2.csv --video " +
                           folder + "/gait.avi");
  ASSERT_EQ(video.run.exit_code, 0) << video.run.out.substr(0, 2000);
  EXPECT_TRUE(Opened(video, "libsoftlab_opencv.so"));
  EXPECT_TRUE(Opened(video, "libopencv_videoio"));
}

TEST(LibrariesTest, MpiIsLoadedForMpiRunsOnly) {
  if (RunCommand("command -v mpirun").exit_code != 0) GTEST_SKIP() << "mpirun is not installed (openmpi-bin)";
  const std::string folder = softlab::testing::MakeTempFolder("libraries_test");
  const std::string mpirun = std::string("timeout 300 mpirun --oversubscribe ") +
                             (getuid() == 0 ? "--allow-run-as-root " : "") + "-np 1 -x LD_DEBUG=files ";
  const Outcome mpi = RunCommand(mpirun + SOFTLAB_BIN + " evolve --robot pneumatic --population 6 --elites 2 --generations 1 "
                                 "--threads 1 --quiet --mpi -o " + folder + "/run");
  if (mpi.out.find("built without MPI") != std::string::npos) GTEST_SKIP() << "softlab was built without MPI";
  ASSERT_EQ(mpi.exit_code, 0) << mpi.out.substr(0, 2000);
  EXPECT_NE(mpi.out.find("libsoftlab_mpi.so"), std::string::npos);
  EXPECT_NE(mpi.out.find("libmpi.so"), std::string::npos);
}

}  // namespace
