// Streaming segmenter cost per frame over whole shared takes, per change detector (paper,
// recurrence, divergence): each iteration pushes every frame of a take through a fresh
// StreamingSegmenter and times each push. Reports the median, p99 and
// max ns per frame, frames/s, and how many 120-fps streams one core sustains (frames/s / 120).
// Without the shared data folder nothing is registered and the program says so.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "mocapseg/acclaim.hpp"
#include "mocapseg/percentile.hpp"
#include "mocapseg/streaming.hpp"

namespace {

struct Take {
  std::string name;
  mocapseg::Skeleton skeleton;
  mocapseg::Motion motion;
};

void bm_stream_take(benchmark::State& state, const Take* take, mocapseg::Method method) {
  mocapseg::StreamParams params;
  params.segmenter.method = method;
  const int frames = take->motion.frames();
  std::vector<double> push_ns(static_cast<std::size_t>(frames));
  double total_ns = 0;
  for (auto _ : state) {
    mocapseg::StreamingSegmenter segmenter(take->skeleton, params);
    for (int t = 0; t < frames; ++t) {
      const auto start = std::chrono::steady_clock::now();
      const auto& events =
          segmenter.push({take->motion.channels.row(t).data(), t, t / mocapseg::kCmuFps});
      benchmark::DoNotOptimize(events.data());
      const auto stop = std::chrono::steady_clock::now();
      push_ns[static_cast<std::size_t>(t)] =
          std::chrono::duration<double, std::nano>(stop - start).count();
    }
    benchmark::DoNotOptimize(segmenter.finish().data());
    for (double ns : push_ns) total_ns += ns;
  }
  const double mean_ns = total_ns / (static_cast<double>(frames) * static_cast<double>(state.iterations()));
  state.counters["median_ns"] = mocapseg::percentile(push_ns, 0.5);
  state.counters["p99_ns"] = mocapseg::percentile(push_ns, 0.99);
  state.counters["max_ns"] = *std::max_element(push_ns.begin(), push_ns.end());
  state.counters["mean_ns"] = mean_ns;
  state.counters["frames/s"] = 1e9 / mean_ns;
  state.counters["streams/core@120"] = 1e9 / mean_ns / mocapseg::kCmuFps;
}

// A session far longer than the history: the take played 64 times over (22 minutes) through one segmenter
// with a 40 s history, as Streaming.ALongSessionTracksOnlyTheChangesItsHistoryHoldsAndLosesNoBoundary
// plays it. Reports the mean ns per frame of the second pass (the first has the detector's
// windows filling, with no score to compute) and of the last: a session of any length should
// cost the same per frame (the changes tracked stay bounded).
void bm_long_session(benchmark::State& state, const Take* take) {
  mocapseg::StreamParams params;
  params.history = 4800;
  const int frames = take->motion.frames();
  const int passes = 64;
  std::vector<double> pass_ns(passes, 0.0);
  for (auto _ : state) {
    mocapseg::StreamingSegmenter segmenter(take->skeleton, params);
    int frame = 0;
    for (int pass = 0; pass < passes; ++pass) {
      const auto start = std::chrono::steady_clock::now();
      for (int t = 0; t < frames; ++t, ++frame)
        benchmark::DoNotOptimize(
            segmenter.push({take->motion.channels.row(t).data(), frame, frame / mocapseg::kCmuFps})
                .data());
      const auto stop = std::chrono::steady_clock::now();
      pass_ns[static_cast<std::size_t>(pass)] +=
          std::chrono::duration<double, std::nano>(stop - start).count() / frames;
    }
    benchmark::DoNotOptimize(segmenter.finish().data());
  }
  const auto iterations = static_cast<double>(state.iterations());
  state.counters["second_pass_mean_ns"] = pass_ns[1] / iterations;
  state.counters["last_pass_mean_ns"] = pass_ns.back() / iterations;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string data = MOCAPSEG_DATA_DIR;
  std::vector<Take> takes;
  for (const auto& [subject, name] : {std::pair{"13", "13_30"}, {"14", "14_14"}, {"86", "86_01"}}) {
    const std::string amc = data + "/cmu/" + name + ".amc";
    if (!std::filesystem::exists(amc)) continue;
    Take take{name, mocapseg::read_asf(data + "/cmu/" + subject + ".asf"), {}};
    take.motion = mocapseg::read_amc(amc, take.skeleton);
    takes.push_back(std::move(take));
  }
  if (takes.empty()) std::printf("streaming_bench: shared data absent (%s/cmu); nothing to run\n", data.c_str());
  using mocapseg::Method;
  for (const Method method : {Method::paper, Method::recurrence, Method::divergence})
    for (const Take& take : takes)
      benchmark::RegisterBenchmark(
          ("StreamTake/" + mocapseg::to_string(method) + "/" + take.name).c_str(), bm_stream_take,
          &take, method)
          ->Unit(benchmark::kMillisecond)
          ->Iterations(3);
  if (!takes.empty())
    benchmark::RegisterBenchmark(("LongSession/recurrence/" + takes.front().name + "x64").c_str(),
                                 bm_long_session, &takes.front())
        ->Unit(benchmark::kMillisecond)
        ->Iterations(3);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
