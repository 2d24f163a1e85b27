#include "compare_command.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "mocapseg/evaluation.hpp"
#include "mocapseg/percentile.hpp"
#include "mocapseg/report.hpp"
#include "mocapseg/segmenter.hpp"
#include "mocapseg/stability.hpp"
#include "options.hpp"
#include "takes.hpp"

namespace mocapseg::cli {

namespace {

/// One method on one take, or the mean of one method's rows.
struct CompareRow {
  std::string take;
  std::string method;
  double segments = 0;
  double truth_segments = 0;
  double max_error_rate = 0;
  double mean_error_rate = 0;
  double precision_60 = 0;
  double recall_60 = 0;
  double f1_60 = 0;
  double f1_120 = 0;
  double coverage = 0;
  double milliseconds = 0;
};

constexpr std::array kNumbers = {
    &CompareRow::segments,     &CompareRow::truth_segments, &CompareRow::max_error_rate,
    &CompareRow::mean_error_rate, &CompareRow::precision_60, &CompareRow::recall_60,
    &CompareRow::f1_60,        &CompareRow::f1_120,         &CompareRow::coverage,
    &CompareRow::milliseconds};

/// Runtime is segment_take's alone: every method gets the same features, computed once per take.
CompareRow score(const LoadedTake& take, const Truth& truth, const SegmenterParams& params) {
  const auto start = std::chrono::steady_clock::now();
  const Segmentation result = segment_take(take.features, at_frame_rate(params, take.fps));
  const std::chrono::duration<double, std::milli> elapsed =
      std::chrono::steady_clock::now() - start;
  const Evaluation e =
      evaluate(segments_at_120_fps(result.segments, result.frames, take.fps), truth);
  return {take.name,
          to_string(params.method),
          static_cast<double>(result.segments.size()),
          static_cast<double>(truth.segments.size()),
          e.max_error_rate,
          e.mean_error_rate,
          e.at_60.precision,
          e.at_60.recall,
          e.at_60.f1,
          e.at_120.f1,
          e.coverage_strict,
          elapsed.count()};
}

CompareRow mean_of(const std::vector<CompareRow>& rows, const std::string& method) {
  CompareRow mean;
  mean.take = "mean";
  mean.method = method;
  int count = 0;
  for (const CompareRow& row : rows) {
    if (row.method != method) continue;
    for (const auto field : kNumbers) mean.*field += row.*field;
    ++count;
  }
  for (const auto field : kNumbers) mean.*field /= count;
  return mean;
}

void print_header() {
  std::printf("%-8s %-16s %5s %5s %6s %6s %6s %6s %6s %6s %6s %8s\n", "take", "method", "segs",
              "truth", "maxER", "meanER", "P@60", "R@60", "F1@60", "F1@120", "cov", "ms");
}

void print_row(const CompareRow& r) {
  std::printf("%-8s %-16s %5.3g %5.3g %6.3f %6.3f %6.3f %6.3f %6.3f %6.3f %6.3f %8.0f\n",
              r.take.c_str(), r.method.c_str(), r.segments, r.truth_segments, r.max_error_rate,
              r.mean_error_rate, r.precision_60, r.recall_60, r.f1_60, r.f1_120, r.coverage,
              r.milliseconds);
}

struct CompareCommand {
  TakeOptions take;
  SegmenterOptions segmenter;
  std::string truth;
  std::string suite;
  std::vector<std::string> methods{"paper-whole-take", "pca", "ppca"};

  void add_to(CLI::App& app) {
    CLI::App* c = app.add_subcommand(
        "compare", "score several segmenters on the same takes (one take, or every take of a "
                   "--suite): segments, error rates, boundary P/R/F1, coverage, runtime");
    add_take_options(*c, take);
    segmenter.add_to(*c);
    c->add_option("--truth", truth, "human labels of the --asf/--amc take")
        ->check(CLI::ExistingFile);
    c->add_option("--suite", suite, "file of 'ASF AMC TRUTH' lines")->check(CLI::ExistingFile);
    c->add_option("--methods", methods,
                  "segmenters to compare, comma-separated (each with the other flags' "
                  "parameters; --method is not used)")
        ->delimiter(',')->capture_default_str();
    c->callback([this] { run(); });
  }

  void run() const {
    std::vector<SegmenterParams> params;
    for (const std::string& name : methods) {
      params.push_back(segmenter.params());
      params.back().method = parse_method(name);
    }
    std::vector<CompareRow> rows;
    const std::vector<SuiteEntry> entries = selected_takes(take, truth, suite, true, "compare");
    print_header();
    for (const SuiteEntry& entry : entries) {
      const LoadedTake loaded = load_take(entry.take);
      const Truth labels =
          read_truth(entry.truth, frame_at_120_fps(loaded.features.frames(), loaded.fps));
      for (const SegmenterParams& p : params) {
        rows.push_back(score(loaded, labels, p));
        print_row(rows.back());
      }
    }
    for (const SegmenterParams& p : params) print_row(mean_of(rows, to_string(p.method)));
  }
};

/// `mocapseg stability`: each method's detection stage on growing prefixes of each take.
struct StabilityCommand {
  TakeOptions take;
  SegmenterOptions segmenter;
  std::string suite;
  std::vector<std::string> methods{"paper-whole-take", "paper", "recurrence", "divergence"};
  PrefixStabilityParams stability;
  std::string format = "table";

  void add_to(CLI::App& app) {
    CLI::App* c = app.add_subcommand(
        "stability", "how causal each change detector is: its detection stage re-run on growing "
                     "prefixes of a take; when each boundary of the whole take appears for good, "
                     "and which ones some prefix announces that the whole take does not");
    add_take_options(*c, take);
    segmenter.add_to(*c);
    c->add_option("--suite", suite, "file of 'ASF AMC TRUTH' lines")->check(CLI::ExistingFile);
    c->add_option("--methods", methods, "change detectors, comma-separated")
        ->delimiter(',')->capture_default_str();
    c->add_option("--step", stability.step, "frames between prefixes")
        ->check(kPositiveFrames)->capture_default_str();
    c->add_option("--tolerance", stability.tolerance,
                  "a prefix's change this close to a whole-take one is that change, frames")
        ->check(kFrames)->capture_default_str();
    c->add_option("--format", format, "table | json")
        ->check(CLI::IsMember({"table", "json"}))->capture_default_str();
    c->callback([this] { run(); });
  }

  void run() const {
    nlohmann::json takes = nlohmann::json::array();
    const std::vector<SuiteEntry> entries = selected_takes(take, "", suite, false, "stability");
    if (format == "table")
      std::printf("%-8s %-16s %7s %9s %9s %9s\n", "take", "method", "changes", "median s",
                  "max s", "transient");
    for (const SuiteEntry& entry : entries) {
      const LoadedTake loaded = load_take(entry.take);
      for (const std::string& name : methods) {
        SegmenterParams params = segmenter.params();
        params.method = parse_method(name);
        const PrefixStabilityParams at_rate{frames_at_rate(stability.step, loaded.fps),
                                            frames_at_rate(stability.tolerance, loaded.fps)};
        const PrefixStability result =
            prefix_stability(loaded.features, at_frame_rate(params, loaded.fps), at_rate);
        std::vector<double> delays;
        nlohmann::json boundaries = nlohmann::json::array();
        for (const StableBoundary& b : result.boundaries) {
          delays.push_back((b.stable_from - b.frame) / loaded.fps);
          boundaries.push_back({{"frame", b.frame}, {"stable_from", b.stable_from}});
        }
        const double median = delays.empty() ? 0 : percentile(delays, 0.5);
        const double max = delays.empty() ? 0 : *std::max_element(delays.begin(), delays.end());
        if (format == "table")
          std::printf("%-8s %-16s %7zu %9.2f %9.2f %9zu\n", loaded.name.c_str(), name.c_str(),
                      result.boundaries.size(), median, max, result.transient.size());
        takes.push_back({{"take", loaded.name}, {"method", name}, {"frames", loaded.features.frames()},
                         {"prefixes", result.prefixes}, {"boundaries", boundaries},
                         {"transient", result.transient}, {"median_delay_s", median},
                         {"max_delay_s", max}, {"params", to_json(params)}});
      }
    }
    if (format == "json")
      std::cout << json_text(nlohmann::json{{"step", stability.step},
                                            {"tolerance", stability.tolerance},
                                            {"takes", takes}})
                << '\n';
  }
};

}  // namespace

void register_compare_command(CLI::App& app) {
  // CLI11 keeps pointers to the commands' fields: they live as long as the process.
  static CompareCommand compare;
  compare.add_to(app);
  static StabilityCommand stability;
  stability.add_to(app);
}

}  // namespace mocapseg::cli
