// Command-line options shared by the subcommands: the take to read and every segmenter parameter.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "mocapseg/segmenter.hpp"
#include "mocapseg/streaming.hpp"

namespace mocapseg::cli {

struct TakeOptions {
  std::string asf;
  std::string amc;
  int frames = 0;  ///< 0 = all
};

void add_take_options(CLI::App& command, TakeOptions& take, bool required);

/// Binds every SegmenterParams field to a flag; defaults are the struct's (the paper's) values.
class SegmenterOptions {
 public:
  void add_to(CLI::App& command);
  /// Converts the string-valued options; throws CLI::ValidationError on a bad name.
  [[nodiscard]] SegmenterParams params() const;

 private:
  SegmenterParams params_;
  std::string method_ = to_string(SegmenterParams{}.method);
  std::string run_test_ = to_string(CoarseParams{}.test);
  std::string refine_ = to_string(RefineParams{}.mode);
};

/// Binds the streaming parameters (window, cadence, history, S, L, context).
void add_stream_options(CLI::App& command, StreamParams& stream);

/// Take name from an AMC path: "../x/13_30.amc" -> "13_30".
[[nodiscard]] std::string take_name(const std::string& amc_path);

}  // namespace mocapseg::cli
