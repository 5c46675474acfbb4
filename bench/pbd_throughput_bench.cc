// PBD stretch-test throughput, single thread: node-steps per second at three
// mesh resolutions. Run: build/bench/pbd_throughput_bench

#include <benchmark/benchmark.h>

#include "softlab/sim/stretch.h"

namespace {

void BM_PbdStretch(benchmark::State& state) {
  softlab::StretchOptions o;
  o.model = softlab::StretchModel::kPbd;
  o.resolution = static_cast<int>(state.range(0));
  o.duration_s = 1.0;
  long node_steps = 0;
  int nodes = 0;
  for (auto _ : state) {
    const softlab::StretchResult result = softlab::RunStretch(o);
    node_steps += static_cast<long>(result.summary.nodes) * result.summary.steps;
    nodes = result.summary.nodes;
    benchmark::DoNotOptimize(result.summary.final_length_m);
  }
  state.counters["nodes"] = nodes;
  state.counters["node_steps_per_s"] =
      benchmark::Counter(static_cast<double>(node_steps), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PbdStretch)->Arg(3)->Arg(6)->Arg(12)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
