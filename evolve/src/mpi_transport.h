#pragma once
// The MPI calls of mpi_pool.cc behind an interface, so that Open MPI is loaded
// only by a run that uses it: the implementation is the plug-in
// libsoftlab_mpi.so (mpi_plugin.cc, core/plugin.h), opened by the first MpiPool.

#include <string>
#include <vector>

namespace softlab {

/// MPI_COMM_WORLD; byte messages with a tag.
class MpiTransport {
 public:
  virtual ~MpiTransport() = default;
  virtual void Init() = 0;  // unless MPI already is
  virtual void Finalize() = 0;  // unless MPI already is
  virtual int Rank() const = 0;
  virtual int Size() const = 0;
  /// One message from `source` (-1: any rank) with any tag.
  virtual std::string Receive(int source, int* tag, int* from) = 0;
  virtual void Send(const std::string& bytes, int destination, int tag) = 0;
  /// Rank 0's `bytes` on every rank.
  virtual std::string Broadcast(const std::string& bytes) = 0;
  /// The smallest `value` over the ranks, on every rank.
  virtual int MinimumOverRanks(int value) = 0;
  /// Every rank's `value`, by rank, on every rank.
  virtual std::vector<int> Gather(int value) = 0;
};

}  // namespace softlab

/// The plug-in's entry point (its only exported symbol).
extern "C" softlab::MpiTransport* softlab_mpi_transport();
