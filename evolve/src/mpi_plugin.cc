// libsoftlab_mpi.so: mpi_transport.h on Open MPI. Its one exported symbol is
// softlab_mpi_transport.

#include <dlfcn.h>
#include <mpi.h>

#include "mpi_transport.h"

namespace softlab {
namespace {

class OpenMpiTransport final : public MpiTransport {
 public:
  void Init() override {
    // Open MPI opens components of its own that look for its symbols in the
    // global scope, where a plug-in's libraries are not: promote libmpi there.
    Dl_info info;
    if (dladdr(reinterpret_cast<void*>(&MPI_Init), &info) != 0 && info.dli_fname != nullptr) {
      dlopen(info.dli_fname, RTLD_NOW | RTLD_GLOBAL | RTLD_NOLOAD);
    }
    int initialized = 0;
    MPI_Initialized(&initialized);
    if (!initialized) MPI_Init(nullptr, nullptr);
  }
  void Finalize() override {
    int finalized = 0;
    MPI_Finalized(&finalized);
    if (!finalized) MPI_Finalize();
  }
  int Rank() const override {
    int rank = 0;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    return rank;
  }
  int Size() const override {
    int size = 1;
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    return size;
  }
  std::string Receive(int source, int* tag, int* from) override {
    MPI_Status status;
    MPI_Probe(source < 0 ? MPI_ANY_SOURCE : source, MPI_ANY_TAG, MPI_COMM_WORLD, &status);
    int count = 0;
    MPI_Get_count(&status, MPI_BYTE, &count);
    std::string buffer(static_cast<size_t>(count), '\0');
    MPI_Recv(buffer.data(), count, MPI_BYTE, status.MPI_SOURCE, status.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    *tag = status.MPI_TAG;
    *from = status.MPI_SOURCE;
    return buffer;
  }
  void Send(const std::string& bytes, int destination, int tag) override {
    MPI_Send(bytes.data(), static_cast<int>(bytes.size()), MPI_BYTE, destination, tag, MPI_COMM_WORLD);
  }
  std::string Broadcast(const std::string& bytes) override {
    int length = static_cast<int>(bytes.size());
    MPI_Bcast(&length, 1, MPI_INT, 0, MPI_COMM_WORLD);
    std::string buffer(static_cast<size_t>(length), '\0');
    if (Rank() == 0) buffer = bytes;
    MPI_Bcast(buffer.data(), length, MPI_CHAR, 0, MPI_COMM_WORLD);
    return buffer;
  }
  int MinimumOverRanks(int value) override {
    int minimum = value;
    MPI_Allreduce(&value, &minimum, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
    return minimum;
  }
  std::vector<int> Gather(int value) override {
    std::vector<int> values(static_cast<size_t>(Size()), 0);
    MPI_Allgather(&value, 1, MPI_INT, values.data(), 1, MPI_INT, MPI_COMM_WORLD);
    return values;
  }
};

}  // namespace
}  // namespace softlab

extern "C" __attribute__((visibility("default"))) softlab::MpiTransport* softlab_mpi_transport() {
  static softlab::OpenMpiTransport transport;
  return &transport;
}
