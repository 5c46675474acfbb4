#include "softlab/evolve/mpi_pool.h"

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "mpi_transport.h"
#include "softlab/core/error.h"
#include "softlab/core/parallel.h"
#include "softlab/core/plugin.h"

#if SOFTLAB_SANITIZE
#include <dlfcn.h>
#include <link.h>
#include <sanitizer/lsan_interface.h>
#endif

namespace softlab {

bool MpiAvailable() { return SOFTLAB_WITH_MPI != 0; }

int LaunchedRanks() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"}) {
    const char* value = std::getenv(name);
    if (value != nullptr && std::atoi(value) > 0) return std::atoi(value);
  }
  return 0;
}

#if SOFTLAB_WITH_MPI

namespace {

enum Tag { kWork = 1, kResult = 2, kStop = 3, kError = 4 };

double Now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

// Little byte buffers: the same binary on every rank (the handshake checks).
template <typename T>
void Put(std::string* buffer, const T& value) {
  buffer->append(reinterpret_cast<const char*>(&value), sizeof(T));
}

template <typename T>
T Take(const std::string& buffer, size_t* at) {
  if (*at + sizeof(T) > buffer.size()) throw InputError("MPI: a truncated message");
  T value;
  std::memcpy(&value, buffer.data() + *at, sizeof(T));
  *at += sizeof(T);
  return value;
}

}  // namespace

struct MpiPool::Impl {
  MpiTransport* mpi{nullptr};  // the plug-in's
  int rank{0};
  int size{1};
  std::vector<int> threads;  // per rank, from the handshake
  MpiStats stats;
};

// Open MPI's plugins (mca_*.so) keep some of what they allocate, in MPI_Init,
// on first use and on Open MPI's own threads, and MPI_Finalize unloads them,
// so a sanitized build's leak report could neither name them nor match the
// "mca_" suppression (tests/sanitizers/options.cc). In that build the
// calling thread's allocations between MPI_Init and MPI_Finalize are left out
// of leak checks (evaluation threads are still checked; the threaded runs
// check the rest), and every loaded plugin is opened once more before
// MPI_Finalize so that it stays loaded and its frames keep their names.
static void LeakChecks(bool on) {
#if SOFTLAB_SANITIZE
  on ? __lsan_enable() : __lsan_disable();
#else
  (void)on;
#endif
}

static void KeepPluginsLoaded() {
#if SOFTLAB_SANITIZE
  dl_iterate_phdr(
      [](dl_phdr_info* info, size_t, void*) {
        const char* name = info->dlpi_name;
        if (name != nullptr && std::strstr(name, "/mca_") != nullptr) {
          dlopen(name, RTLD_LAZY | RTLD_NOLOAD);  // one more reference, never closed
        }
        return 0;
      },
      nullptr);
#endif
}

MpiPool::MpiPool() : impl_(std::make_unique<Impl>()) {
  if (LaunchedRanks() == 0) {
    throw UsageError("--mpi: this process was not started by mpirun (or srun); run "
                     "'mpirun -np N softlab evolve ... --mpi', or leave --mpi out to use threads");
  }
  using Entry = MpiTransport* (*)();
  impl_->mpi = reinterpret_cast<Entry>(PluginEntry("mpi", "softlab_mpi_transport", "evolve --mpi"))();
  LeakChecks(false);
  impl_->mpi->Init();
  impl_->rank = impl_->mpi->Rank();
  impl_->size = impl_->mpi->Size();
}

MpiPool::~MpiPool() {
  KeepPluginsLoaded();
  impl_->mpi->Finalize();
  LeakChecks(true);
}

int MpiPool::rank() const { return impl_->rank; }
int MpiPool::size() const { return impl_->size; }
const MpiStats& MpiPool::stats() const { return impl_->stats; }

void MpiPool::Handshake(const std::string& identity, int threads) {
  // Rank 0's identity to every rank, then who differs (the lowest rank).
  const std::string reference = impl_->mpi->Broadcast(identity);
  const int first = impl_->mpi->MinimumOverRanks(reference == identity ? impl_->size : impl_->rank);
  if (first < impl_->size) {
    throw InputError("--mpi: rank " + std::to_string(first) +
                     " runs a different softlab version or problem than rank 0 (same binary, robot, material and "
                     "options on every rank, please)");
  }
  impl_->threads = impl_->mpi->Gather(threads);
}

std::vector<Evaluation> MpiPool::Evaluate(const std::vector<std::vector<double>>& genomes) {
  const double start = Now();
  std::vector<Evaluation> results(genomes.size());
  size_t next = 0, done = 0;
  // Sends the next batch to `worker`, if any is left; false if none was.
  auto send_batch = [&](int worker) {
    if (next >= genomes.size()) return false;
    const size_t count = std::min(genomes.size() - next, static_cast<size_t>(std::max(1, impl_->threads[worker])));
    std::string buffer;
    Put<int32_t>(&buffer, static_cast<int32_t>(count));
    for (size_t k = 0; k < count; ++k, ++next) {
      Put<int32_t>(&buffer, static_cast<int32_t>(next));
      Put<int32_t>(&buffer, static_cast<int32_t>(genomes[next].size()));
      for (double gene : genomes[next]) Put<double>(&buffer, gene);
    }
    impl_->mpi->Send(buffer, worker, kWork);
    ++impl_->stats.messages;
    ++impl_->stats.batches;
    impl_->stats.bytes += static_cast<long>(buffer.size());
    return true;
  };
  for (int worker = 1; worker < impl_->size; ++worker) send_batch(worker);
  while (done < genomes.size()) {
    int tag = 0, from = 0;
    const std::string buffer = impl_->mpi->Receive(-1, &tag, &from);
    ++impl_->stats.messages;
    impl_->stats.bytes += static_cast<long>(buffer.size());
    if (tag != kResult) throw InputError("MPI: rank " + std::to_string(from) + " sent an unexpected message");
    size_t at = 0;
    impl_->stats.worker_compute_s += Take<double>(buffer, &at);
    const int32_t count = Take<int32_t>(buffer, &at);
    for (int32_t k = 0; k < count; ++k) {
      const int32_t index = Take<int32_t>(buffer, &at);
      if (index < 0 || static_cast<size_t>(index) >= results.size()) throw InputError("MPI: a result out of range");
      Evaluation& e = results[index];
      e.fitness = Take<double>(buffer, &at);
      e.failed = Take<uint8_t>(buffer, &at) != 0;
      const uint32_t length = Take<uint32_t>(buffer, &at);
      if (at + length > buffer.size()) throw InputError("MPI: a truncated message");
      e.failure.assign(buffer.data() + at, length);
      at += length;
      ++done;
    }
    send_batch(from);
  }
  impl_->stats.evaluate_s += Now() - start;
  return results;
}

void MpiPool::Serve(const Evaluator& evaluate, int threads) {
  for (;;) {
    int tag = 0, from = 0;
    const std::string buffer = impl_->mpi->Receive(0, &tag, &from);
    if (tag == kStop) return;
    if (tag == kError) throw InputError("rank 0 stopped the run: " + buffer);
    size_t at = 0;
    const int32_t count = Take<int32_t>(buffer, &at);
    std::vector<int32_t> indices(count);
    std::vector<std::vector<double>> genes(count);
    for (int32_t k = 0; k < count; ++k) {
      indices[k] = Take<int32_t>(buffer, &at);
      genes[k].resize(static_cast<size_t>(Take<int32_t>(buffer, &at)));
      for (double& gene : genes[k]) gene = Take<double>(buffer, &at);
    }
    std::vector<Evaluation> results(count);
    const double start = Now();
    ParallelFor(count, threads, [&](int k) {
      try {
        results[k] = evaluate(genes[k]);
      } catch (const std::exception& e) {
        results[k].failed = true;
        results[k].failure = e.what();
      }
    });
    std::string reply;
    Put<double>(&reply, Now() - start);
    Put<int32_t>(&reply, count);
    for (int32_t k = 0; k < count; ++k) {
      Put<int32_t>(&reply, indices[k]);
      Put<double>(&reply, results[k].fitness);
      Put<uint8_t>(&reply, results[k].failed ? 1 : 0);
      Put<uint32_t>(&reply, static_cast<uint32_t>(results[k].failure.size()));
      reply += results[k].failure;
    }
    impl_->mpi->Send(reply, 0, kResult);
  }
}

void MpiPool::Stop() {
  for (int worker = 1; worker < impl_->size; ++worker) impl_->mpi->Send("", worker, kStop);
}

void MpiPool::Fail(const std::string& message) {
  for (int worker = 1; worker < impl_->size; ++worker) impl_->mpi->Send(message, worker, kError);
}

#else  // built without MPI

struct MpiPool::Impl {
  MpiStats stats;
};

MpiPool::MpiPool() : impl_(std::make_unique<Impl>()) {
  throw UsageError("--mpi: this softlab was built without MPI (install Debian's libopenmpi-dev and rebuild; "
                   "cmake -DSOFTLAB_WITH_MPI=ON)");
}
MpiPool::~MpiPool() = default;
int MpiPool::rank() const { return 0; }
int MpiPool::size() const { return 1; }
const MpiStats& MpiPool::stats() const { return impl_->stats; }
void MpiPool::Handshake(const std::string&, int) {}
std::vector<Evaluation> MpiPool::Evaluate(const std::vector<std::vector<double>>&) { return {}; }
void MpiPool::Serve(const Evaluator&, int) {}
void MpiPool::Stop() {}
void MpiPool::Fail(const std::string&) {}

#endif

}  // namespace softlab
