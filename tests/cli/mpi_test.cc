// softlab evolve across MPI ranks (mpirun --oversubscribe: more ranks than
// this machine's cores): the same hall of fame as the threaded run, resuming
// on another rank count, and clear errors that stop every rank. Skipped when
// softlab was built without MPI or mpirun is missing.

#include <gtest/gtest.h>
#include <unistd.h>

#include <string>

#include "common/run_command.h"
#include "common/temp_folder.h"

namespace {

using softlab::testing::Outcome;
using softlab::testing::ReadText;
using softlab::testing::RunCommand;

const std::string kEvolveProblem = std::string(SOFTLAB_BIN) +
                                   " evolve --robot pneumatic --population 12 --elites 2 --seed 5 --warmup-periods 0 "
                                   "--quiet";
// One scored gait period and no warm-up: what is tested is the ranks' sharing, not the gaits.
const std::string kEvolve = kEvolveProblem + " --periods 1";

// mpirun with N ranks; root needs Open MPI's explicit consent.
std::string Mpirun(int ranks) {
  return std::string("timeout 300 mpirun --oversubscribe ") + (getuid() == 0 ? "--allow-run-as-root " : "") +
         "-np " + std::to_string(ranks) + " ";
}

class MpiTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!SOFTLAB_WITH_MPI) GTEST_SKIP() << "softlab was built without MPI (SOFTLAB_WITH_MPI=OFF)";
    if (RunCommand("command -v mpirun").exit_code != 0) GTEST_SKIP() << "mpirun is not installed (openmpi-bin)";
    folder_ = softlab::testing::MakeTempFolder("mpi_test");
  }
  std::string folder_;
};

TEST_F(MpiTest, ThreeRanksGiveTheThreadedHallOfFameAndResumeOnTwo) {
  const Outcome threaded = RunCommand(kEvolve + " --threads 2 --generations 3 -o " + folder_ + "/threads");
  ASSERT_EQ(threaded.exit_code, 0) << threaded.out;
  const Outcome mpi = RunCommand(Mpirun(3) + kEvolve + " --threads 1 --mpi --generations 3 -o " + folder_ + "/mpi");
  ASSERT_EQ(mpi.exit_code, 0) << mpi.out;
  EXPECT_NE(mpi.out.find("mpi: 2 workers"), std::string::npos) << mpi.out;
  const std::string hall = ReadText(folder_ + "/threads/hall_of_fame.json");
  ASSERT_FALSE(hall.empty());
  EXPECT_EQ(ReadText(folder_ + "/mpi/hall_of_fame.json"), hall);
  EXPECT_EQ(ReadText(folder_ + "/mpi/best.json"), ReadText(folder_ + "/threads/best.json"));

  // Two generations on 3 ranks, then resumed to 3 on 2 ranks.
  const Outcome first = RunCommand(Mpirun(3) + kEvolve + " --threads 1 --mpi --generations 2 -o " + folder_ + "/resumed");
  ASSERT_EQ(first.exit_code, 0) << first.out;
  const Outcome second =
      RunCommand(Mpirun(2) + kEvolve + " --threads 1 --mpi --generations 3 --resume -o " + folder_ + "/resumed");
  ASSERT_EQ(second.exit_code, 0) << second.out;
  EXPECT_NE(second.out.find("resumed from generation 2"), std::string::npos) << second.out;
  EXPECT_EQ(ReadText(folder_ + "/resumed/hall_of_fame.json"), hall);
}

TEST_F(MpiTest, BadUseIsAClearErrorAndEveryRankExits) {
  // --mpi without mpirun.
  const Outcome alone = RunCommand(kEvolve + " --threads 1 --mpi --generations 1 -o " + folder_ + "/alone");
  EXPECT_EQ(alone.exit_code, 2) << alone.out;
  EXPECT_NE(alone.out.find("not started by mpirun"), std::string::npos) << alone.out;
  // Rank 0 cannot write its run folder: both ranks stop, the worker saying why.
  const Outcome unwritable = RunCommand(Mpirun(2) + kEvolve + " --threads 1 --mpi --generations 1 -o /proc/softlab_run");
  EXPECT_NE(unwritable.exit_code, 0) << unwritable.out;
  EXPECT_NE(unwritable.out.find("/proc/softlab_run"), std::string::npos) << unwritable.out;
  EXPECT_NE(unwritable.out.find("rank 0 stopped the run"), std::string::npos) << unwritable.out;
  EXPECT_NE(unwritable.exit_code, 124) << "a rank hung";
  // Two ranks that do not run the same problem (here rank 1 scores more periods).
  const std::string prefix = std::string("timeout 300 mpirun --oversubscribe ") + (getuid() == 0 ? "--allow-run-as-root " : "");
  const Outcome mismatch =
      RunCommand(prefix + "-np 1 " + kEvolve + " --threads 1 --mpi --generations 1 -o " + folder_ + "/mismatch" +
                 " : -np 1 " + kEvolveProblem + " --threads 1 --mpi --generations 1 --periods 3 -o " + folder_ +
                 "/mismatch");
  EXPECT_NE(mismatch.exit_code, 0) << mismatch.out;
  EXPECT_NE(mismatch.out.find("rank 1 runs a different softlab version or problem than rank 0"), std::string::npos)
      << mismatch.out;
  EXPECT_NE(mismatch.exit_code, 124) << "a rank hung";
}

// The seed-sweep recipe runs without Slurm too: two array tasks by hand,
// then the collection, whose table holds both seeds per generation.
TEST(SlurmRecipeTest, SeedSweepAndItsCollection) {
  const std::string folder = softlab::testing::MakeTempFolder("seed_sweep");
  const std::string env = "cd " + std::string(SOFTLAB_SOURCE_DIR) + " && SLURM_CPUS_PER_TASK=1 SOFTLAB=" + SOFTLAB_BIN + " ";
  for (int seed : {1, 2}) {
    const Outcome task =
        RunCommand(env + "SLURM_ARRAY_TASK_ID=" + std::to_string(seed) + " scripts/slurm/seeds.sbatch " + folder +
                   " --population 8 --generations 2 --elites 2 --periods 1 --warmup-periods 0");
    ASSERT_EQ(task.exit_code, 0) << task.out;
  }
  const Outcome collect = RunCommand(env + "scripts/slurm/collect-seeds " + folder);
  ASSERT_EQ(collect.exit_code, 0) << collect.out;
  EXPECT_NE(collect.out.find("compare-runs: 2 runs, generation 2 (2 runs)"), std::string::npos) << collect.out;
  const std::string table = ReadText(folder + "/comparison.csv");
  EXPECT_EQ(table.rfind("generation,runs,median_best,q1_best,q3_best,min_best,max_best\n1,2,", 0), 0u) << table;
  EXPECT_NE(table.find("\n2,2,"), std::string::npos) << table;
  EXPECT_FALSE(ReadText(folder + "/comparison.png").empty());
  const Outcome unset = RunCommand(env + "scripts/slurm/seeds.sbatch " + folder);
  EXPECT_NE(unset.exit_code, 0);
  EXPECT_NE(unset.out.find("SLURM_ARRAY_TASK_ID is not set"), std::string::npos) << unset.out;
}

}  // namespace
