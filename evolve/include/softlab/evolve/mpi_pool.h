#pragma once
// Genome evaluation across MPI ranks for `softlab evolve --mpi`. Rank 0 runs
// the genetic algorithm and writes the run folder; every other rank is a
// worker that evaluates genomes. Work goes out as a dynamic queue: each
// worker holds one batch (as many genomes as it has threads) at a time and
// gets the next when it returns its results, so fast and slow simulations
// even out. Messages carry genes and results only (a few hundred bytes), never
// worlds. Results are stored by genome index, so a run gives the same results
// for any number of ranks and threads.
//
// Failures stop every rank: a rank whose softlab version or problem differs
// from rank 0's (checked by a handshake before any work), an error on rank 0
// (an unwritable run folder, a bad checkpoint) sent to the workers, or a rank
// that dies (MPI's default error handler aborts the job).

#include <memory>
#include <string>
#include <vector>

#include "softlab/evolve/evolution.h"

namespace softlab {

/// True if softlab was built with MPI (SOFTLAB_WITH_MPI).
bool MpiAvailable();

/// The number of ranks this process was started with by mpirun or srun
/// (Open MPI's OMPI_COMM_WORLD_SIZE, or PMI_SIZE), 0 if neither.
int LaunchedRanks();

/// Traffic and time of the pool, rank 0's view.
struct MpiStats {
  long messages{0};          // sent and received by rank 0
  long bytes{0};
  double evaluate_s{0.0};    // wall time rank 0 spent in Evaluate
  double worker_compute_s{0.0};  // simulation time the workers reported
  int batches{0};
};

class MpiPool {
 public:
  /// Initializes MPI; UsageError if softlab was built without it or the
  /// process was not launched by mpirun. Finalizes in the destructor. With
  /// one rank there are no workers: rank 0 evaluates with its own threads.
  MpiPool();
  ~MpiPool();
  MpiPool(const MpiPool&) = delete;
  MpiPool& operator=(const MpiPool&) = delete;

  int rank() const;
  int size() const;

  /// Every rank: compares `identity` (softlab version, problem, gene count)
  /// with rank 0's and exchanges thread counts. Throws InputError on every
  /// rank if any rank differs, naming it.
  void Handshake(const std::string& identity, int threads);

  /// Rank 0: evaluates `genomes` on the workers; results by index.
  std::vector<Evaluation> Evaluate(const std::vector<std::vector<double>>& genomes);

  /// Workers: evaluates what rank 0 sends until it says stop. Throws
  /// InputError if rank 0 reports an error instead.
  void Serve(const Evaluator& evaluate, int threads);

  /// Rank 0: the run is over (Stop), or failed with `message` (Fail): the
  /// workers return from Serve, or throw with the message.
  void Stop();
  void Fail(const std::string& message);

  const MpiStats& stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace softlab
