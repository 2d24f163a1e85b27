#include "takes.hpp"

#include <CLI/CLI.hpp>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>

namespace mocapseg::cli {

void report_warnings(const Motion& motion) {
  for (const std::string& warning : motion.warnings)
    std::cerr << "mocapseg: warning: " << warning << '\n';
}

LoadedTake load_take(const TakeOptions& options) {
  options.require();
  LoadedTake take{replay::read_take(options), options.name(), {}};
  report_warnings(take.motion);
  take.features = compute_features(take.skeleton, take.motion);
  return take;
}

sinks::ClipFormat clip_format(const Skeleton& skeleton, const BvhLayout& bvh_layout) {
  return bvh_layout.file_order.empty() ? sinks::amc_clips(skeleton) : sinks::bvh_clips(bvh_layout);
}

void write_take_clips(const std::string& folder, const LoadedTake& take,
                      const std::vector<Interval>& segments) {
  const auto written = sinks::write_clips(folder, take.name,
                                          clip_format(take.skeleton, take.bvh_layout),
                                          take.motion.channels, segments);
  std::cerr << "mocapseg: " << take.name << ": " << written.size() << " clips in " << folder
            << '\n';
}

std::vector<SuiteEntry> read_suite(const std::string& path) {
  // A device (/dev/zero) would be read for ever: a suite is a file of lines.
  if (!std::filesystem::is_regular_file(path))
    throw std::runtime_error(path + ": a suite is a text file, and this is not a regular file");
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open suite file");
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  std::vector<SuiteEntry> entries;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    std::istringstream fields(line);
    std::string asf, amc, truth;
    if (!(fields >> asf) || asf[0] == '#') continue;
    if (!(fields >> amc >> truth))
      throw std::runtime_error(path + ":" + std::to_string(number) + ": expected 'ASF AMC TRUTH'");
    // Member by member: GCC 12 warns (maybe-uninitialized) on the nested aggregate temporary.
    SuiteEntry& entry = entries.emplace_back();
    entry.take.asf = (folder / asf).string();
    entry.take.amc = (folder / amc).string();
    entry.truth = (folder / truth).string();
    // Named by the line that lists them: a file given as --suite that is not one fails here.
    for (const auto& [role, file] : {std::pair{"ASF", &entry.take.asf},
                                     std::pair{"AMC", &entry.take.amc},
                                     std::pair{"TRUTH", &entry.truth}})
      if (!std::filesystem::is_regular_file(*file))
        throw std::runtime_error(path + ":" + std::to_string(number) +
                                 ": expected 'ASF AMC TRUTH'; " + role + " " + *file +
                                 " is not a file");
  }
  if (entries.empty()) throw std::runtime_error(path + ": no takes listed");
  return entries;
}

std::vector<SuiteEntry> selected_takes(const TakeOptions& take, const std::string& truth,
                                       const std::string& suite, bool needs_truth,
                                       const std::string& command) {
  if (suite.empty() && (!take.given() || (needs_truth && truth.empty())))
    throw CLI::ValidationError(command + " needs --asf and --amc (or --bvh)" +
                               (needs_truth ? " with --truth" : "") + ", or --suite");
  std::vector<SuiteEntry> list;
  if (suite.empty()) {
    SuiteEntry& entry = list.emplace_back();
    entry.take = take;
    entry.truth = truth;
  } else {
    list = read_suite(suite);
  }
  for (SuiteEntry& entry : list) {
    entry.take.frames = take.frames;
    entry.take.fps = take.fps;
  }
  return list;
}

}  // namespace mocapseg::cli
