// Acclaim ASF/AMC reader (ASF 1.10 as CMU ships it) and the skeleton/motion it produces.
//
// Conventions (Acclaim spec, as CMU's own viewer reads it):
// - An order string such as "XYZ" applies X first, then Y, then Z: R = Rz * Ry * Rx (column
//   vectors). The same holds for a bone's dof order (rx ry rz -> Rz * Ry * Rx).
// - Positions are returned in metres: file lengths are inches scaled by `:units length`
//   (CMU: 0.45), so metres = value / length * 0.0254.
#pragma once

#include <Eigen/Dense>
#include <numbers>
#include <ostream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace mocapseg {

/// A parse error; what() reads `file:line: what was expected`, or `file: ...` when no line was
/// read (an empty file: line 0).
class ParseError : public std::runtime_error {
 public:
  ParseError(const std::string& file, int line, const std::string& message);
  [[nodiscard]] const std::string& file() const { return file_; }
  [[nodiscard]] int line() const { return line_; }

 private:
  std::string file_;
  int line_;
};

/// One degree of freedom of a bone or of the root, in the order the file lists them.
enum class Dof { tx, ty, tz, rx, ry, rz, l };

struct Bone {
  std::string name;
  int parent = -1;                  ///< index into Skeleton::bones; -1 for the root
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  ///< direction * length, metres, rest pose
  Eigen::Matrix3d axis = Eigen::Matrix3d::Identity();  ///< C: local axes in world rest frame
                                                       ///< (identity for a bone with no 'axis')
  std::vector<Dof> dofs;            ///< channel order in the AMC file
  int first_channel = 0;            ///< where this bone's values start in a frame's channel row
};

struct Skeleton {
  std::string name;
  std::string source;               ///< file it was read from, for messages
  double metres_per_unit = 0.0254 / 0.45;
  double radians_per_unit = std::numbers::pi / 180.0;
  Eigen::Vector3d root_position = Eigen::Vector3d::Zero();  ///< metres
  std::vector<Bone> bones;          ///< bones[0] is the root; parents come before children
  int channels = 0;                 ///< values per AMC frame over all bones

  /// Numbers the channels in bone order: each bone's first_channel, and `channels`.
  void number_channels();
  /// Index of a bone by name, or -1.
  [[nodiscard]] int find(std::string_view bone_name) const;
  /// Index of a bone by name; throws std::out_of_range naming the bone when absent.
  [[nodiscard]] int index_of(std::string_view bone_name) const;
};

/// Channel values, one row per frame in a Skeleton's channel order, in the file's units.
using ChannelRows = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct Motion {
  std::string source;
  ChannelRows channels;  ///< frames x channels
  std::vector<std::string> warnings;  ///< non-fatal problems (a truncated last frame), file:line
  [[nodiscard]] int frames() const { return static_cast<int>(channels.rows()); }
};

/// Reads an ASF skeleton. Throws ParseError on malformed content (among it a channel listed
/// twice in a 'dof' or the root's 'order', a 'direction' of zero, a bone 'length' below 0 or
/// above 1 km, a second 'name' in one bone), std::runtime_error when the file cannot be opened.
/// 'id', 'limits', 'bodymass' and 'cofmass' are skipped unread.
[[nodiscard]] Skeleton read_asf(const std::string& path);
[[nodiscard]] Skeleton parse_asf(std::string_view text, const std::string& source);

/// Reads an AMC motion for `skeleton`. A truncated last frame is dropped with a warning; every
/// other problem throws ParseError. `max_frames` > 0 stops after that many frames.
/// read_asf, read_amc and read_bvh refuse a file that is not text (a NUL byte, or a line over
/// 1 MiB) with a ParseError at that line as soon as they reach it, so /dev/zero ends at once.
[[nodiscard]] Motion read_amc(const std::string& path, const Skeleton& skeleton,
                              int max_frames = 0);
[[nodiscard]] Motion parse_amc(std::string_view text, const Skeleton& skeleton,
                               const std::string& source, int max_frames = 0);

/// Writes `rows` (frames x skeleton.channels) as an AMC motion of `skeleton`: a header naming the
/// skeleton's file, then frames numbered from 1, one line per bone with dofs. Each value is
/// written in the shortest form that reads back to the same double, so read_amc of the output
/// returns `rows` exactly. Throws std::invalid_argument when `rows` has not skeleton.channels
/// columns.
void write_amc(std::ostream& out, const Skeleton& skeleton,
               const Eigen::Ref<const ChannelRows>& rows);

}  // namespace mocapseg
