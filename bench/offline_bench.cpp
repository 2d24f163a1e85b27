// Offline pipeline benchmarks over the three shared CMU takes (13_30, 14_14, 86_01):
// reading ASF+AMC, forward kinematics, feature extraction, segmentation, and all of it end to
// end. Every benchmark reports frames/s and ns/frame for the whole take.
//
// Data comes from MOCAPSEG_DATA_DIR/cmu; when that folder is absent nothing is registered and
// the program says so and exits 0.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <exception>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "mocapseg/acclaim.hpp"
#include "mocapseg/features.hpp"
#include "mocapseg/kinematics.hpp"
#include "mocapseg/segmenter.hpp"

namespace {

namespace fs = std::filesystem;

struct TakeSpec {
  const char* subject;
  const char* take;
};

constexpr TakeSpec kTakes[] = {{"13", "13_30"}, {"14", "14_14"}, {"86", "86_01"}};

/// One take read once up front; benchmarks that do not measure reading share it.
struct Take {
  std::string name;
  std::string asf_path;
  std::string amc_path;
  mocapseg::Skeleton skeleton;
  mocapseg::Motion motion;
  mocapseg::TakeFeatures features;
};

void set_frame_counters(benchmark::State& state, int frames) {
  const auto value = static_cast<double>(frames);
  state.counters["frames/s"] =
      benchmark::Counter(value, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["ns/frame"] = benchmark::Counter(
      value * 1e-9, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

void bm_read_asf_amc(benchmark::State& state, const Take* take) {
  for (auto _ : state) {
    mocapseg::Skeleton skeleton = mocapseg::read_asf(take->asf_path);
    mocapseg::Motion motion = mocapseg::read_amc(take->amc_path, skeleton);
    benchmark::DoNotOptimize(skeleton);
    benchmark::DoNotOptimize(motion);
  }
  set_frame_counters(state, take->motion.frames());
}

void bm_features(benchmark::State& state, const Take* take) {
  for (auto _ : state) {
    mocapseg::TakeFeatures features = mocapseg::compute_features(take->skeleton, take->motion);
    benchmark::DoNotOptimize(features);
  }
  set_frame_counters(state, take->motion.frames());
}

void bm_kinematics(benchmark::State& state, const Take* take) {
  const mocapseg::Kinematics kinematics(take->skeleton);
  mocapseg::JointPositions positions(3, kinematics.joints());
  const int frames = take->motion.frames();
  for (auto _ : state) {
    for (int frame = 0; frame < frames; ++frame) {
      kinematics.pose(take->motion.channels.row(frame).data(), positions);
      benchmark::DoNotOptimize(positions.data());
      benchmark::ClobberMemory();
    }
  }
  set_frame_counters(state, frames);
}

void bm_segment(benchmark::State& state, const Take* take) {
  const mocapseg::SegmenterParams params;
  for (auto _ : state) {
    mocapseg::Segmentation segmentation = mocapseg::segment_take(take->features, params);
    benchmark::DoNotOptimize(segmentation);
  }
  set_frame_counters(state, take->features.frames());
}

void bm_end_to_end(benchmark::State& state, const Take* take) {
  const mocapseg::SegmenterParams params;
  for (auto _ : state) {
    const mocapseg::Skeleton skeleton = mocapseg::read_asf(take->asf_path);
    const mocapseg::Motion motion = mocapseg::read_amc(take->amc_path, skeleton);
    const mocapseg::TakeFeatures features = mocapseg::compute_features(skeleton, motion);
    mocapseg::Segmentation segmentation = mocapseg::segment_take(features, params);
    benchmark::DoNotOptimize(segmentation);
  }
  set_frame_counters(state, take->motion.frames());
}

/// Reads every take; returns false (after printing why) when the data folder is absent.
bool load_takes(std::vector<std::unique_ptr<Take>>& takes) {
  const fs::path cmu = fs::path(MOCAPSEG_DATA_DIR) / "cmu";
  std::error_code error;
  if (!fs::is_directory(cmu, error)) {
    std::printf("offline_bench: shared data is absent (%s not found); no benchmarks registered\n",
                cmu.string().c_str());
    return false;
  }
  for (const TakeSpec& spec : kTakes) {
    auto take = std::make_unique<Take>();
    take->name = spec.take;
    take->asf_path = (cmu / (std::string(spec.subject) + ".asf")).string();
    take->amc_path = (cmu / (std::string(spec.take) + ".amc")).string();
    if (!fs::is_regular_file(take->asf_path, error) || !fs::is_regular_file(take->amc_path, error)) {
      std::printf("offline_bench: take %s is absent under %s; skipped\n", spec.take,
                  cmu.string().c_str());
      continue;
    }
    take->skeleton = mocapseg::read_asf(take->asf_path);
    take->motion = mocapseg::read_amc(take->amc_path, take->skeleton);
    take->features = mocapseg::compute_features(take->skeleton, take->motion);
    takes.push_back(std::move(take));
  }
  return true;
}

void register_take(const Take* take) {
  using Fn = void (*)(benchmark::State&, const Take*);
  struct Entry {
    const char* name;
    Fn fn;
  };
  constexpr Entry kEntries[] = {{"ReadAsfAmc", bm_read_asf_amc},
                                {"Features", bm_features},
                                {"Kinematics", bm_kinematics},
                                {"Segment", bm_segment},
                                {"EndToEnd", bm_end_to_end}};
  for (const Entry& entry : kEntries) {
    const std::string name = std::string(entry.name) + "/" + take->name;
    benchmark::RegisterBenchmark(name.c_str(), entry.fn, take)->Unit(benchmark::kMillisecond);
  }
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;

  std::vector<std::unique_ptr<Take>> takes;
  try {
    if (!load_takes(takes)) {
      benchmark::Shutdown();
      return 0;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "offline_bench: cannot load the shared takes: %s\n", e.what());
    benchmark::Shutdown();
    return 1;
  }
  if (takes.empty()) {
    std::printf("offline_bench: no shared take is present; no benchmarks registered\n");
    benchmark::Shutdown();
    return 0;
  }
  for (const auto& take : takes) register_take(take.get());

  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
