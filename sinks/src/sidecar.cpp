#include "mocapseg/sinks/sidecar.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "mocapseg/report.hpp"

namespace mocapseg::sinks {

namespace {

/// Writes what `write` puts on a stream to `path`; false if any of it failed. Checked after the
/// close: a full disk shows only when the buffer is flushed.
bool write_file(const std::string& path, const std::function<void(std::ostream&)>& write) {
  std::ofstream file(path);
  write(file);
  file.close();
  return !file.fail();
}

/// Writes `path` whole or not at all: into `<path>.partial`, renamed over `path` once complete,
/// so that a tool watching the folder never reads half a file and a failed write (a full disk)
/// leaves the previous version, not an empty one. Throws std::runtime_error naming `path` and
/// `what` it is.
void write_whole_file(const std::string& path, const std::string& what,
                      const std::function<void(std::ostream&)>& write) {
  const std::string partial = path + ".partial";
  const bool written = write_file(partial, write);
  std::error_code renamed;
  if (written) std::filesystem::rename(partial, path, renamed);
  if (!written || renamed) {
    std::filesystem::remove(partial, renamed);
    throw std::runtime_error(path + ": cannot write the " + what);
  }
}

/// Where a file of the take goes: `take` made a file name (take_file_name), so that a name
/// from a flag or a capture system's trigger cannot reach outside `folder`.
std::string take_path(const std::string& folder, const std::string& take,
                      const std::string& suffix) {
  return (std::filesystem::path(folder) / (take_file_name(take) + suffix)).string();
}

}  // namespace

std::string take_file_name(std::string take) {
  if (take.empty()) return "take";
  for (char& c : take)
    if (c == '/' || c == '\\' || c == '"' || static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
      c = '_';
  if (std::all_of(take.begin(), take.end(), [](char c) { return c == '.'; }))
    std::fill(take.begin(), take.end(), '_');
  return take;
}

std::string sidecar_json(const std::string& take, double fps,
                         const std::vector<Interval>& segments, const nlohmann::json& params) {
  nlohmann::json list = nlohmann::json::array();
  for (std::size_t i = 0; i < segments.size(); ++i)
    list.push_back({{"segment", i}, {"start", segments[i].start}, {"end", segments[i].end},
                    {"status", "final"}, {"revision", 1}});
  return json_text(nlohmann::json{{"take", take},
                                  {"fps", fps},
                                  {"frames", "0-based, start and end inclusive"},
                                  {"segments", list},
                                  {"params", params}},
                   2) +
         '\n';
}

std::string sidecar_csv(const std::string& take, double fps,
                        const std::vector<Interval>& segments) {
  std::ostringstream csv;
  csv << "# frames 0-based, start and end inclusive\ntake,fps,segment,start,end,status,revision\n";
  for (std::size_t i = 0; i < segments.size(); ++i)
    csv << take << ',' << fps << ',' << i << ',' << segments[i].start << ',' << segments[i].end
        << ",final,1\n";
  return std::move(csv).str();
}

void write_sidecars(const std::string& folder, const std::string& take, double fps,
                    const std::vector<Interval>& segments, const nlohmann::json& params) {
  std::filesystem::create_directories(folder);
  struct Sidecar {
    std::string path, text;
  };
  const Sidecar sidecars[] = {
      {take_path(folder, take, ".segments.json"), sidecar_json(take, fps, segments, params)},
      {take_path(folder, take, ".segments.csv"), sidecar_csv(take, fps, segments)}};
  for (const Sidecar& sidecar : sidecars)
    write_whole_file(sidecar.path, "sidecar",
                     [&sidecar](std::ostream& out) { out << sidecar.text; });
}

ClipFormat amc_clips(const Skeleton& skeleton) {
  return {"amc", [skeleton](std::ostream& out, const Eigen::Ref<const ChannelRows>& rows) {
            write_amc(out, skeleton, rows);
          }};
}

ClipFormat bvh_clips(BvhLayout layout) {
  return {"bvh", [layout = std::move(layout)](std::ostream& out,
                                              const Eigen::Ref<const ChannelRows>& rows) {
            write_bvh(out, layout, rows);
          }};
}

std::string clip_path(const std::string& folder, const std::string& take,
                      const ClipFormat& format, std::size_t k) {
  return take_path(folder, take, ".segment-" + std::to_string(k) + "." + format.extension);
}

void require_clip_within(const std::string& take, Eigen::Index frames, const Interval& segment) {
  if (segment.start < 0 || segment.end >= frames || segment.empty())
    throw std::invalid_argument("clips of " + take + ": segment " + std::to_string(segment.start) +
                                "-" + std::to_string(segment.end) + " is not within its " +
                                std::to_string(frames) + " frames");
}

void write_clip(const std::string& path, const ClipFormat& format,
                const Eigen::Ref<const ChannelRows>& frames) {
  write_whole_file(path, "clip", [&](std::ostream& out) { format.write(out, frames); });
}

std::vector<std::string> write_clips(const std::string& folder, const std::string& take,
                                     const ClipFormat& format,
                                     const Eigen::Ref<const ChannelRows>& rows,
                                     const std::vector<Interval>& segments) {
  for (const Interval& segment : segments) require_clip_within(take, rows.rows(), segment);
  std::filesystem::create_directories(folder);
  std::vector<std::string> paths;
  for (std::size_t k = 0; k < segments.size(); ++k) {
    paths.push_back(clip_path(folder, take, format, k));
    write_clip(paths.back(), format, rows.middleRows(segments[k].start, segments[k].length()));
  }
  return paths;
}

}  // namespace mocapseg::sinks
