#include "mocapseg/acclaim.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <optional>
#include <sstream>

#include "shortest_number.hpp"
#include "text_lines.hpp"

namespace mocapseg {

ParseError::ParseError(const std::string& file, int line, const std::string& message)
    : std::runtime_error(file + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " +
                         message),
      file_(file),
      line_(line) {}

void Skeleton::number_channels() {
  channels = 0;
  for (Bone& bone : bones) {
    bone.first_channel = channels;
    channels += static_cast<int>(bone.dofs.size());
  }
}

int Skeleton::find(std::string_view bone_name) const {
  for (std::size_t i = 0; i < bones.size(); ++i)
    if (bones[i].name == bone_name) return static_cast<int>(i);
  return -1;
}

int Skeleton::index_of(std::string_view bone_name) const {
  const int index = find(bone_name);
  if (index < 0)
    throw std::out_of_range("skeleton '" + name + "' has no bone '" + std::string(bone_name) +
                            "'");
  return index;
}

namespace {

constexpr double kMetresPerInch = 0.0254;

// A bone a kilometre long is no body's (CMU's longest is under 0.5 m), so a longer one comes from a
// corrupt 'length' or ':units'. Refusing it at its line also keeps the features finite: forward
// kinematics sums offsets and the features square distances, which overflow from about 1e154 m.
constexpr double kMaxBoneMetres = 1000;

Eigen::Matrix3d axis_rotation(char axis, double radians) {
  const Eigen::Vector3d unit = axis == 'X'   ? Eigen::Vector3d::UnitX()
                               : axis == 'Y' ? Eigen::Vector3d::UnitY()
                                             : Eigen::Vector3d::UnitZ();
  return Eigen::AngleAxisd(radians, unit).toRotationMatrix();
}

/// R for angles applied in `order` (first letter first): R = R_last * ... * R_first.
Eigen::Matrix3d ordered_rotation(std::string_view order, const Eigen::Vector3d& radians_xyz) {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  for (char axis : order) rotation = axis_rotation(axis, radians_xyz[axis - 'X']) * rotation;
  return rotation;
}

bool parse_dof(std::string_view token, Dof& dof) {
  static const std::map<std::string_view, Dof> names = {
      {"tx", Dof::tx}, {"ty", Dof::ty}, {"tz", Dof::tz}, {"rx", Dof::rx},
      {"ry", Dof::ry}, {"rz", Dof::rz}, {"l", Dof::l}};
  std::string lower(token);
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const auto it = names.find(lower);
  if (it == names.end()) return false;
  dof = it->second;
  return true;
}

bool is_axis_order(std::string_view token) {
  if (token.size() != 3) return false;
  for (char axis : std::string_view("XYZ"))
    if (token.find(axis) == std::string_view::npos) return false;
  return true;
}

/// Reads the ASF section by section; every method knows the current line for its messages.
class AsfParser {
 public:
  AsfParser(std::string_view text, const std::string& source) : lines_(text), source_(source) {
    skeleton_.source = source;
    Bone root;
    root.name = "root";
    skeleton_.bones.push_back(std::move(root));
  }

  Skeleton parse() {
    bool saw_root = false, saw_bones = false;
    while (lines_.next()) {
      const auto& tokens = lines_.tokens();
      if (tokens.empty() || tokens[0][0] == '#') continue;  // blank or comment
      const std::string_view keyword = tokens[0];
      if (keyword == ":version" || keyword == ":documentation" || keyword == ":mass") {
        skip_section();
      } else if (keyword == ":name") {
        skeleton_.name = tokens.size() > 1 ? std::string(tokens[1]) : "";
      } else if (keyword == ":units") {
        parse_units();
      } else if (keyword == ":root") {
        parse_root();
        saw_root = true;
      } else if (keyword == ":bonedata") {
        parse_bonedata();
        saw_bones = true;
      } else if (keyword == ":hierarchy") {
        parse_hierarchy();
      } else if (keyword[0] == ':') {
        skip_section();  // unknown sections are allowed by the format
      } else {
        fail("expected a ':section' keyword, got '" + std::string(keyword) + "'");
      }
    }
    if (!saw_root) fail("expected a ':root' section before the end of the file");
    if (!saw_bones) fail("expected a ':bonedata' section before the end of the file");
    finish();
    return std::move(skeleton_);
  }

 private:
  [[noreturn]] void fail(const std::string& message) const {
    throw ParseError(source_, lines_.number(), message);
  }

  double number(std::size_t index) const {
    const auto& tokens = lines_.tokens();
    if (index >= tokens.size())
      fail("expected a number after '" + std::string(tokens[0]) + "', got end of line");
    double value = 0;
    if (!parse_finite(tokens[index], value))
      fail("expected a finite number, got '" + std::string(tokens[index]) + "'");
    return value;
  }

  Eigen::Vector3d vector3(std::size_t first) const {
    return {number(first), number(first + 1), number(first + 2)};
  }

  /// Appends the current line's channels (its tokens after the first) to `dofs`; `expected`
  /// names the valid ones for the message. A channel given twice would take two columns of a
  /// frame for one rotation.
  void append_dofs(std::vector<Dof>& dofs, const std::string& expected) const {
    const auto& tokens = lines_.tokens();
    for (std::size_t i = 1; i < tokens.size(); ++i) {
      Dof dof{};
      if (!parse_dof(tokens[i], dof))
        fail("expected " + expected + ", got '" + std::string(tokens[i]) + "'");
      if (std::find(dofs.begin(), dofs.end(), dof) != dofs.end())
        fail("expected each channel once, got '" + std::string(tokens[i]) + "' twice");
      dofs.push_back(dof);
    }
  }

  /// The current 'direction' line's vector scaled to length 1, or zero (a bone of length 0 may
  /// have no direction; parse_bone refuses one with a length).
  Eigen::Vector3d unit_direction() const {
    const Eigen::Vector3d direction = vector3(1);
    const double norm = direction.stableNorm();  // no overflow at 1e200, no underflow at 1e-200
    return norm > 0 ? Eigen::Vector3d(direction / norm) : Eigen::Vector3d::Zero();
  }

  /// The current 'length' line's bone length, in file units: 0 or more, at most kMaxBoneMetres.
  double bone_length() const {
    const double length = number(1);
    const std::string token(lines_.tokens()[1]);
    if (length < 0) fail("expected a bone 'length' of 0 or more, got " + token);
    const double metres = length * metres_per_unit();
    if (metres > kMaxBoneMetres) {
      std::ostringstream message;
      message << "expected a bone 'length' of at most " << kMaxBoneMetres << " m, got " << token
              << " (" << metres << " m)";
      fail(message.str());
    }
    return length;
  }

  /// Sections with free text: skip until the next line that starts a section.
  void skip_section() {
    while (lines_.peek_starts_section() == false && lines_.next()) {
    }
  }

  void parse_units() {
    while (!lines_.peek_starts_section() && lines_.next()) {
      const auto& tokens = lines_.tokens();
      if (tokens.size() < 2) continue;
      if (tokens[0] == "length") {
        const double length = number(1);
        if (length <= 0) fail("expected a positive 'length' unit, got " + std::string(tokens[1]));
        length_unit_ = length;
      } else if (tokens[0] == "angle") {
        if (tokens[1] == "deg") degrees_ = true;
        else if (tokens[1] == "rad") degrees_ = false;
        else fail("expected 'angle deg' or 'angle rad', got '" + std::string(tokens[1]) + "'");
      }
    }
  }

  void parse_root() {
    Bone& root = skeleton_.bones[0];
    while (!lines_.peek_starts_section() && lines_.next()) {
      const auto& tokens = lines_.tokens();
      if (tokens.empty()) continue;
      if (tokens[0] == "order") {
        root.dofs.clear();
        append_dofs(root.dofs, "a root channel (TX TY TZ RX RY RZ)");
      } else if (tokens[0] == "axis") {
        if (tokens.size() < 2 || !is_axis_order(tokens[1]))
          fail("expected a root axis order such as 'XYZ'");
        root_axis_order_ = std::string(tokens[1]);
      } else if (tokens[0] == "position") {
        root_position_ = vector3(1);
      } else if (tokens[0] == "orientation") {
        root_orientation_ = vector3(1);
      } else {
        fail("expected order, axis, position or orientation in ':root', got '" +
             std::string(tokens[0]) + "'");
      }
    }
  }

  void parse_bonedata() {
    while (!lines_.peek_starts_section() && lines_.next()) {
      const auto& tokens = lines_.tokens();
      if (tokens.empty()) continue;
      if (tokens[0] != "begin") fail("expected 'begin' of a bone, got '" + std::string(tokens[0]) + "'");
      parse_bone();
    }
  }

  void parse_bone() {
    const int begin_line = lines_.number();
    Bone bone;
    Eigen::Vector3d direction = Eigen::Vector3d::Zero();
    double length = 0;
    int direction_line = begin_line;  // where a zero direction is named: its line, if any
    bool saw_end = false;
    while (lines_.next()) {
      const auto& tokens = lines_.tokens();
      if (tokens.empty()) continue;
      const std::string_view key = tokens[0];
      if (key == "end") {
        saw_end = true;
        break;
      }
      if (key == "id") continue;
      if (key == "name") {
        if (tokens.size() < 2) fail("expected a bone name after 'name'");
        // Two bones run together (an 'end' and 'begin' lost) would otherwise become the second.
        if (!bone.name.empty())
          fail("expected 'end' of bone '" + bone.name + "' before another 'name', got 'name " +
               std::string(tokens[1]) + "'");
        bone.name = std::string(tokens[1]);
      } else if (key == "direction") {
        direction = unit_direction();
        direction_line = lines_.number();
      } else if (key == "length") {
        length = bone_length();
      } else if (key == "axis") {
        if (tokens.size() < 5 || !is_axis_order(tokens[4]))
          fail("expected 'axis <x> <y> <z> <order>' such as 'axis 0 0 20 XYZ'");
        bone.axis = ordered_rotation(tokens[4], vector3(1) * angle_scale());
      } else if (key == "dof") {
        append_dofs(bone.dofs, "a dof (rx ry rz tx ty tz l)");
      } else if (key == "limits" || key[0] == '(') {
        continue;  // limits constrain an animator, not a reader: the motion is taken as recorded
      } else if (key == "bodymass" || key == "cofmass") {
        continue;
      } else {
        fail("expected a bone field (id, name, direction, length, axis, dof, limits), got '" +
             std::string(key) + "'");
      }
    }
    if (!saw_end) throw ParseError(source_, begin_line, "bone has no 'end' before end of file");
    if (bone.name.empty()) throw ParseError(source_, begin_line, "bone has no 'name'");
    if (skeleton_.find(bone.name) >= 0)
      throw ParseError(source_, begin_line, "bone '" + bone.name + "' is defined twice");
    // A bone with a length must point somewhere; one of length 0 (a joint that only rotates)
    // may have a zero direction, as some exporters write it.
    if (length > 0 && direction.isZero(0))
      throw ParseError(source_, direction_line,
                       "bone '" + bone.name + "' has a 'length' but no 'direction' that is not zero");
    bone.offset = direction * length * metres_per_unit();
    skeleton_.bones.push_back(std::move(bone));
    begin_line_.push_back(begin_line);
  }

  void parse_hierarchy() {
    parent_line_.resize(skeleton_.bones.size(), 0);
    bool saw_begin = false;
    while (lines_.next()) {
      const auto& tokens = lines_.tokens();
      if (tokens.empty()) continue;
      if (tokens[0] == "begin") {
        saw_begin = true;
        continue;
      }
      if (tokens[0] == "end") return;
      if (!saw_begin) fail("expected 'begin' after ':hierarchy'");
      const int parent = skeleton_.find(tokens[0]);
      if (parent < 0) fail("hierarchy names unknown bone '" + std::string(tokens[0]) + "'");
      for (std::size_t i = 1; i < tokens.size(); ++i) {
        const int child = skeleton_.find(tokens[i]);
        if (child <= 0) fail("hierarchy names unknown bone '" + std::string(tokens[i]) + "'");
        if (skeleton_.bones[static_cast<std::size_t>(child)].parent >= 0)
          fail("bone '" + std::string(tokens[i]) + "' has two parents");
        skeleton_.bones[static_cast<std::size_t>(child)].parent = parent;
        parent_line_[static_cast<std::size_t>(child)] = lines_.number();
      }
    }
    fail("expected 'end' of ':hierarchy' before end of file");
  }

  /// Orders bones so parents precede children, numbers channels, converts root units.
  void finish() {
    Bone& root = skeleton_.bones[0];
    root.axis = ordered_rotation(root_axis_order_, root_orientation_ * angle_scale());
    skeleton_.root_position = root_position_ * metres_per_unit();
    skeleton_.metres_per_unit = metres_per_unit();
    skeleton_.radians_per_unit = angle_scale();
    sort_parents_first();
    skeleton_.number_channels();
  }

  void sort_parents_first() {
    std::vector<Bone>& bones = skeleton_.bones;
    for (std::size_t i = 1; i < bones.size(); ++i)
      if (bones[i].parent < 0)
        throw ParseError(source_, begin_line_[i - 1],
                         "bone '" + bones[i].name + "' is not in the ':hierarchy'");
    std::vector<Bone> sorted;
    std::vector<int> new_index(bones.size(), -1);
    sorted.push_back(bones[0]);
    new_index[0] = 0;
    // Repeated sweeps: each adds the bones whose parent is placed; a cycle adds nothing.
    while (sorted.size() < bones.size()) {
      const std::size_t before = sorted.size();
      for (std::size_t i = 1; i < bones.size(); ++i) {
        const int parent = bones[i].parent;
        if (new_index[i] >= 0 || new_index[static_cast<std::size_t>(parent)] < 0) continue;
        new_index[i] = static_cast<int>(sorted.size());
        sorted.push_back(bones[i]);
        sorted.back().parent = new_index[static_cast<std::size_t>(parent)];
      }
      if (sorted.size() == before) cycle_error(new_index);
    }
    bones = std::move(sorted);
  }

  /// Reports a cycle among the unplaced bones at the hierarchy line that closed it.
  [[noreturn]] void cycle_error(const std::vector<int>& new_index) const {
    const std::vector<Bone>& bones = skeleton_.bones;
    std::size_t bone = 1;
    while (new_index[bone] >= 0) ++bone;
    // Following parents from an unplaced bone ends inside the cycle after at most n steps.
    for (std::size_t step = 0; step < bones.size(); ++step)
      bone = static_cast<std::size_t>(bones[bone].parent);
    std::size_t closing = bone;
    for (std::size_t i = static_cast<std::size_t>(bones[bone].parent); i != bone;
         i = static_cast<std::size_t>(bones[i].parent))
      if (parent_line_[i] > parent_line_[closing]) closing = i;
    throw ParseError(source_, parent_line_[closing],
                     "':hierarchy' has a cycle through bone '" + bones[closing].name + "'");
  }

  double metres_per_unit() const { return kMetresPerInch / length_unit_; }
  double angle_scale() const { return degrees_ ? std::numbers::pi / 180.0 : 1.0; }

  TextLines lines_;
  std::string source_;
  Skeleton skeleton_;
  double length_unit_ = 1.0;  // the spec's default when ':units' omits length
  bool degrees_ = true;
  std::string root_axis_order_ = "XYZ";
  Eigen::Vector3d root_position_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d root_orientation_ = Eigen::Vector3d::Zero();
  std::vector<int> begin_line_;   // per non-root bone, in definition order: its 'begin' line
  std::vector<int> parent_line_;  // per bone: the ':hierarchy' line that gave it its parent
};

/// Reads AMC frames; a frame is its number line followed by one line per bone with dofs.
class AmcParser {
 public:
  AmcParser(std::string_view text, const Skeleton& skeleton, const std::string& source,
            int max_frames)
      : lines_(text), skeleton_(skeleton), source_(source), max_frames_(max_frames) {
    for (const Bone& bone : skeleton.bones)
      if (!bone.dofs.empty()) ++bones_with_dofs_;
  }

  Motion parse() {
    Motion motion;
    motion.source = source_;
    skip_header();
    std::vector<double> row(static_cast<std::size_t>(skeleton_.channels));
    int frame_line = 0;
    int frames_read = 0;
    while (max_frames_ <= 0 || frames_read < max_frames_) {
      const FrameStatus status = read_frame(row, frame_line);
      if (status == FrameStatus::end) break;
      if (status == FrameStatus::truncated) {
        motion.warnings.push_back(source_ + ":" + std::to_string(frame_line) + ": frame " +
                                  std::to_string(expected_number_) +
                                  " is truncated at the end of the file; dropped");
        break;
      }
      frames_.insert(frames_.end(), row.begin(), row.end());
      ++frames_read;
      ++expected_number_;
    }
    if (frames_.empty()) throw ParseError(source_, lines_.number(), "expected at least one frame");
    const auto frames = static_cast<Eigen::Index>(frames_.size()) / skeleton_.channels;
    motion.channels = Eigen::Map<const decltype(motion.channels)>(frames_.data(), frames,
                                                                  skeleton_.channels);
    return motion;
  }

 private:
  enum class FrameStatus { complete, truncated, end };

  [[noreturn]] void fail(const std::string& message) const {
    throw ParseError(source_, lines_.number(), message);
  }

  void skip_header() {
    while (lines_.peek()) {
      const auto& tokens = lines_.peek_tokens();
      if (!tokens.empty() && tokens[0][0] != '#' && tokens[0][0] != ':') return;
      lines_.next();
    }
  }

  FrameStatus read_frame(std::vector<double>& row, int& frame_line) {
    if (!next_content_line()) return FrameStatus::end;
    frame_line = lines_.number();
    // A frame number cut short on the last line ("24" of "2465") starts a truncated frame.
    if (have_first_ && bones_with_dofs_ > 0 && lines_.at_last_line() &&
        lines_.tokens().size() == 1 &&
        std::to_string(expected_number_).starts_with(lines_.tokens()[0]))
      return FrameStatus::truncated;
    check_frame_number();
    std::vector<bool>& seen = seen_;
    seen.assign(skeleton_.bones.size(), false);
    int bones_read = 0;
    while (bones_read < bones_with_dofs_) {
      if (!next_content_line()) return FrameStatus::truncated;
      if (parse_int(lines_.tokens()[0]))
        fail("frame " + std::to_string(expected_number_) + " has " + std::to_string(bones_read) +
             " of " + std::to_string(bones_with_dofs_) + " bones before the next frame number");
      const int bone = read_bone_line(row, seen);
      if (bone < 0) return FrameStatus::truncated;
      // Only bones with dofs make a frame complete; a listed dof-less bone is extra.
      if (!skeleton_.bones[static_cast<std::size_t>(bone)].dofs.empty()) ++bones_read;
    }
    return FrameStatus::complete;
  }

  /// True when the last line of the file could be a cut-short bone line: a name that is a
  /// prefix of a bone's, or `token` (its last value) a prefix of a number such as "-" or "1e-".
  bool cut_short(std::string_view token, bool is_name) {
    if (!lines_.at_last_line()) return false;
    if (is_name) {
      for (const Bone& bone : skeleton_.bones)
        if (std::string_view(bone.name).starts_with(token)) return true;
      return false;
    }
    return number_prefix(token);
  }

  /// Reads one bone line and returns the bone's index, or -1 when the line is the cut-short
  /// last line of the file (a truncated frame, not an error).
  int read_bone_line(std::vector<double>& row, std::vector<bool>& seen) {
    const auto& tokens = lines_.tokens();
    const int index = skeleton_.find(tokens[0]);
    if (index < 0) {
      if (tokens.size() == 1 && cut_short(tokens[0], true)) return -1;
      fail("bone '" + std::string(tokens[0]) + "' is not in the skeleton " + skeleton_.source);
    }
    const Bone& bone = skeleton_.bones[static_cast<std::size_t>(index)];
    if (seen[static_cast<std::size_t>(index)]) fail("bone '" + bone.name + "' appears twice in frame " + std::to_string(expected_number_));
    seen[static_cast<std::size_t>(index)] = true;
    const std::size_t expected = bone.dofs.size();
    if (tokens.size() - 1 != expected) {
      if (tokens.size() - 1 < expected && lines_.at_last_line()) return -1;
      fail("expected " + std::to_string(expected) + " values for '" + bone.name + "', got " +
           std::to_string(tokens.size() - 1));
    }
    for (std::size_t i = 0; i < expected; ++i) {
      double value = 0;
      if (!parse_finite(tokens[i + 1], value)) {
        if (i + 1 == expected && cut_short(tokens[i + 1], false)) return -1;
        fail("expected a finite number for '" + bone.name + "' value " + std::to_string(i + 1) +
             ", got '" + std::string(tokens[i + 1]) + "'");
      }
      row[static_cast<std::size_t>(bone.first_channel) + i] = value;
    }
    return index;
  }

  void check_frame_number() {
    const auto& tokens = lines_.tokens();
    const std::optional<int> parsed = tokens.size() == 1 ? parse_int(tokens[0]) : std::nullopt;
    if (!parsed)
      fail(frames_.empty() ? "expected a frame number, got '" + std::string(lines_.text()) + "'"
                           : "expected frame number " + std::to_string(expected_number_) +
                                 ", got '" + std::string(lines_.text()) + "'");
    const int number = *parsed;
    if (!have_first_) expected_number_ = number;
    have_first_ = true;
    if (number != expected_number_)
      fail("expected frame number " + std::to_string(expected_number_) + ", got " +
           std::to_string(number));
  }

  bool next_content_line() {
    while (lines_.next())
      if (!lines_.tokens().empty()) return true;
    return false;
  }

  TextLines lines_;
  const Skeleton& skeleton_;
  std::string source_;
  int max_frames_;
  int bones_with_dofs_ = 0;
  bool have_first_ = false;         // the first frame's number (any int) sets the count
  long long expected_number_ = 0;  // 64-bit: a frame numbered INT_MAX must not overflow it
  std::vector<double> frames_;
  std::vector<bool> seen_;
};

}  // namespace

Skeleton parse_asf(std::string_view text, const std::string& source) {
  return AsfParser(text, source).parse();
}

Skeleton read_asf(const std::string& path) { return parse_asf(read_text_file(path), path); }

Motion parse_amc(std::string_view text, const Skeleton& skeleton, const std::string& source,
                 int max_frames) {
  return AmcParser(text, skeleton, source, max_frames).parse();
}

Motion read_amc(const std::string& path, const Skeleton& skeleton, int max_frames) {
  return parse_amc(read_text_file(path), skeleton, path, max_frames);
}

void write_amc(std::ostream& out, const Skeleton& skeleton,
               const Eigen::Ref<const ChannelRows>& rows) {
  if (rows.cols() != skeleton.channels)
    throw std::invalid_argument("write_amc: " + std::to_string(rows.cols()) +
                                " values a frame for a skeleton of " +
                                std::to_string(skeleton.channels) + " channels");
  const bool degrees = std::abs(skeleton.radians_per_unit - std::numbers::pi / 180.0) < 1e-12;
  out << "#!OML:ASF " << skeleton.source << '\n'
      << ":FULLY-SPECIFIED\n"
      << (degrees ? ":DEGREES\n" : ":RADIANS\n");
  for (Eigen::Index frame = 0; frame < rows.rows(); ++frame) {
    out << frame + 1 << '\n';
    for (const Bone& bone : skeleton.bones) {
      if (bone.dofs.empty()) continue;
      out << bone.name;
      for (std::size_t i = 0; i < bone.dofs.size(); ++i) {
        out << ' ';
        write_shortest(out, rows(frame, bone.first_channel + static_cast<Eigen::Index>(i)));
      }
      out << '\n';
    }
  }
}

}  // namespace mocapseg
