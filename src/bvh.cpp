#include "mocapseg/bvh.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <span>
#include <unordered_map>
#include <unordered_set>

#include "shortest_number.hpp"
#include "text_lines.hpp"

namespace mocapseg {

namespace {

struct ParsedJoint {
  std::string name;
  int parent = -1;
  int line = 0;  // of its ROOT or JOINT keyword
  bool has_offset = false;
  bool has_channels = false;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // file units
  std::vector<Dof> channels;                         // file order
  std::vector<std::string_view> channel_names;       // for messages
  int first_value = 0;                               // where its values start in a file row
  std::vector<Eigen::Vector3d> end_sites;            // file units
};

bool parse_channel(std::string_view token, Dof& dof) {
  static constexpr std::pair<std::string_view, Dof> kNames[] = {
      {"xposition", Dof::tx}, {"yposition", Dof::ty}, {"zposition", Dof::tz},
      {"xrotation", Dof::rx}, {"yrotation", Dof::ry}, {"zrotation", Dof::rz}};
  std::string lower(token);
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  for (const auto& [name, value] : kNames)
    if (lower == name) {
      dof = value;
      return true;
    }
  return false;
}

bool is_position(Dof dof) { return dof == Dof::tx || dof == Dof::ty || dof == Dof::tz; }

/// Reads the hierarchy token by token (braces and keywords may share or split lines), then the
/// motion line by line (one frame per line), then builds the Skeleton described in bvh.hpp.
class BvhParser {
 public:
  BvhParser(std::string_view text, const std::string& source, double metres_per_unit)
      : text_(text), lines_(text), source_(source), metres_per_unit_(metres_per_unit) {}

  BvhTake parse() {
    parse_hierarchy();
    parse_motion_header();
    read_frames();
    return build();
  }

 private:
  enum class RowStatus { complete, truncated };

  [[noreturn]] void fail(const std::string& message) const {
    throw ParseError(source_, lines_.number(), message);
  }

  bool next_token(std::string_view& token) {
    while (token_index_ >= lines_.tokens().size()) {
      if (!lines_.next()) return false;
      token_index_ = 0;
    }
    token = lines_.tokens()[token_index_++];
    return true;
  }

  std::string_view required(const std::string& what) {
    std::string_view token;
    if (!next_token(token)) fail("expected " + what + ", got end of file");
    return token;
  }

  void expect(std::string_view keyword, const std::string& context) {
    const std::string_view token = required("'" + std::string(keyword) + "'" + context);
    if (token != keyword)
      fail("expected '" + std::string(keyword) + "'" + context + ", got '" + std::string(token) +
           "'");
  }

  double number(const std::string& what) {
    const std::string_view token = required(what);
    double value = 0;
    if (!parse_finite(token, value))
      fail("expected a finite number for " + what + ", got '" + std::string(token) + "'");
    return value;
  }

  Eigen::Vector3d vector3(const std::string& what) {
    const double x = number(what + " x");
    const double y = number(what + " y");
    return {x, y, number(what + " z")};
  }

  void parse_hierarchy() {
    expect("HIERARCHY", " at the start of the file");
    expect("ROOT", " after HIERARCHY");
    std::vector<int> open = {open_joint(-1)};  // joints whose closing '}' is still to come
    while (!open.empty()) {
      const int current = open.back();
      const std::string joint = "joint '" + joints_[static_cast<std::size_t>(current)].name + "'";
      const std::string_view token =
          required("OFFSET, CHANNELS, JOINT, End Site or '}' in " + joint);
      if (token == "OFFSET") {
        ParsedJoint& parsed = joints_[static_cast<std::size_t>(current)];
        if (parsed.has_offset) fail(joint + " has a second OFFSET");
        parsed.offset = vector3("the OFFSET of " + joint);
        parsed.has_offset = true;
      } else if (token == "CHANNELS") {
        parse_channels(current);
      } else if (token == "JOINT") {
        open.push_back(open_joint(current));
      } else if (token == "End") {
        expect("Site", " after 'End'");
        expect("{", " after 'End Site'");
        expect("OFFSET", " in the End Site of " + joint);
        const Eigen::Vector3d offset = vector3("the End Site OFFSET of " + joint);
        expect("}", " closing the End Site of " + joint);
        joints_[static_cast<std::size_t>(current)].end_sites.push_back(offset);
      } else if (token == "}") {
        if (!joints_[static_cast<std::size_t>(current)].has_offset) fail(joint + " has no OFFSET");
        open.pop_back();
      } else {
        fail("expected OFFSET, CHANNELS, JOINT, End Site or '}' in " + joint + ", got '" +
             std::string(token) + "'");
      }
    }
  }

  /// Reads "<name> {" after ROOT or JOINT and returns the new joint's index.
  int open_joint(int parent) {
    ParsedJoint joint;
    joint.name = std::string(required("a joint name"));
    joint.parent = parent;
    joint.line = lines_.number();
    // A map, not a search of joints_: a search per joint made 40,000 joints take seconds.
    const auto [first, added] = joint_lines_.emplace(joint.name, joint.line);
    if (!added)
      fail("joint '" + joint.name + "' is defined twice (first on line " +
           std::to_string(first->second) + ")");
    expect("{", " after joint '" + joint.name + "'");
    joints_.push_back(std::move(joint));
    return static_cast<int>(joints_.size()) - 1;
  }

  void parse_channels(int current) {
    ParsedJoint& joint = joints_[static_cast<std::size_t>(current)];
    if (joint.has_channels) fail("joint '" + joint.name + "' has a second CHANNELS");
    joint.has_channels = true;
    const std::string_view count_token = required("a channel count after CHANNELS");
    const int count = parse_int(count_token).value_or(-1);  // not an int: refused as negative
    if (count < 0)
      fail("expected a channel count after CHANNELS, got '" + std::string(count_token) + "'");
    joint.first_value = values_;
    for (int i = 0; i < count; ++i) {
      const std::string_view name =
          required("a channel name (e.g. Zrotation) in joint '" + joint.name + "'");
      Dof dof{};
      if (!parse_channel(name, dof))
        fail("expected a channel name (Xposition ... Zrotation) in joint '" + joint.name +
             "', got '" + std::string(name) + "'");
      if (is_position(dof) && current != 0)
        fail("position channel '" + std::string(name) + "' in joint '" + joint.name +
             "': only the ROOT may translate");
      joint.channels.push_back(dof);
      joint.channel_names.push_back(name);
    }
    values_ += count;
  }

  void parse_motion_header() {
    std::string_view token;
    if (!next_token(token)) fail("expected 'MOTION' after the hierarchy, got end of file");
    if (token == "ROOT") fail("a second ROOT is not supported");
    if (token != "MOTION")
      fail("expected 'MOTION' after the hierarchy, got '" + std::string(token) + "'");
    // Up to the keyword itself, which may share a line with the hierarchy's last brace.
    hierarchy_ = text_.substr(0, static_cast<std::size_t>(token.data() - text_.data()));
    if (values_ == 0) fail("the hierarchy declares no CHANNELS, so frames would be empty");
    expect("Frames:", " after MOTION");
    const std::string_view count = required("a frame count after 'Frames:'");
    declared_ = parse_int(count).value_or(0);  // not an int: refused as no frames
    if (declared_ < 1)
      fail("expected a positive frame count after 'Frames:', got '" + std::string(count) + "'");
    frames_line_ = lines_.number();
    expect("Frame", " after the frame count");
    expect("Time:", " after 'Frame'");
    frame_time_ = number("'Frame Time:'");
    if (frame_time_ <= 0)
      fail("expected a positive 'Frame Time:', got " + std::to_string(frame_time_));
    if (token_index_ < lines_.tokens().size())
      fail("expected the end of the line after 'Frame Time:', got '" +
           std::string(lines_.tokens()[token_index_]) + "'");
  }

  void read_frames() {
    const auto values = static_cast<std::size_t>(values_);
    // Every value takes at least two characters: a bound on the rows a hostile count can reserve.
    const auto fitting = text_.size() / (2 * values) + 1;
    rows_.reserve(std::min(static_cast<std::size_t>(declared_), fitting) * values);
    std::vector<double> row(values);
    int frames = 0;
    bool truncated = false;
    while (lines_.next()) {
      if (lines_.tokens().empty()) continue;
      if (frames == declared_)
        fail("more frames than 'Frames: " + std::to_string(declared_) + "' on line " +
             std::to_string(frames_line_) + " declares");
      if (read_row(row, frames) == RowStatus::truncated) {
        warnings_.push_back(source_ + ":" + std::to_string(lines_.number()) + ": frame " +
                            std::to_string(frames) +
                            " is truncated at the end of the file; dropped");
        truncated = true;
        break;
      }
      rows_.insert(rows_.end(), row.begin(), row.end());
      ++frames;
    }
    if (frames == 0) fail("expected at least one complete frame");
    if (!truncated && frames < declared_)
      warnings_.push_back(source_ + ":" + std::to_string(lines_.number()) + ": 'Frames: " +
                          std::to_string(declared_) + "' on line " + std::to_string(frames_line_) +
                          ", but the file ends after " + std::to_string(frames) + " frames");
    frames_ = frames;
  }

  RowStatus read_row(std::vector<double>& row, int frame) {
    const auto& tokens = lines_.tokens();
    if (tokens.size() != row.size()) {
      if (tokens.size() < row.size() && lines_.at_last_line()) return RowStatus::truncated;
      fail("expected " + std::to_string(row.size()) + " values in frame " + std::to_string(frame) +
           ", got " + std::to_string(tokens.size()));
    }
    for (std::size_t i = 0; i < row.size(); ++i) {
      if (parse_finite(tokens[i], row[i])) continue;
      if (i + 1 == row.size() && lines_.at_last_line() && number_prefix(tokens[i]))
        return RowStatus::truncated;
      fail("expected a finite number for value " + std::to_string(i + 1) + " (" +
           channel_label(static_cast<int>(i)) + ") of frame " + std::to_string(frame) + ", got '" +
           std::string(tokens[i]) + "'");
    }
    return RowStatus::complete;
  }

  /// "LeftKnee Zrotation" for a value's index in a file row.
  std::string channel_label(int value) const {
    for (const ParsedJoint& joint : joints_) {
      const int index = value - joint.first_value;
      if (index >= 0 && index < static_cast<int>(joint.channels.size()))
        return joint.name + " " + std::string(joint.channel_names[static_cast<std::size_t>(index)]);
    }
    return "?";
  }

  /// The name table matching more joint names; empty when none matches (no joint is named).
  std::span<const BvhBoneName> name_table() const {
    const auto matches = [&](std::span<const BvhBoneName> table) {
      return std::count_if(joints_.begin(), joints_.end(), [&](const ParsedJoint& joint) {
        return std::any_of(table.begin(), table.end(),
                           [&](const BvhBoneName& row) { return row.joint == joint.name; });
      });
    };
    const auto max_names = matches(kCmuBvh3dsMaxNames);
    const auto motion_builder = matches(kCmuBvhMotionBuilderNames);
    if (max_names == 0 && motion_builder == 0) return {};
    if (motion_builder > max_names) return kCmuBvhMotionBuilderNames;
    return kCmuBvh3dsMaxNames;
  }

  static std::string_view table_name(std::span<const BvhBoneName> table, std::string_view joint,
                                     bool end_site) {
    for (const BvhBoneName& row : table)
      if (row.joint == joint && row.end_site == end_site) return row.bone;
    return {};
  }

  /// Appends `bone` to `skeleton`, whose bone names are `names` (a set: Skeleton::find per bone
  /// made 40,000 joints take seconds).
  int add_bone(Skeleton& skeleton, std::unordered_set<std::string>& names, Bone bone,
               int line) const {
    if (!names.insert(bone.name).second)
      throw ParseError(source_, line, "two bones would be named '" + bone.name + "'");
    skeleton.bones.push_back(std::move(bone));
    return static_cast<int>(skeleton.bones.size()) - 1;
  }

  BvhTake build() const {
    BvhTake take;
    Skeleton& skeleton = take.skeleton;
    skeleton.name = std::filesystem::path(source_).stem().string();
    skeleton.source = source_;
    skeleton.metres_per_unit = metres_per_unit_;
    skeleton.radians_per_unit = std::numbers::pi / 180.0;
    const std::span<const BvhBoneName> table = name_table();
    std::unordered_set<std::string> names;

    std::vector<int> rotation_bone(joints_.size());  // where each joint's children hang
    for (std::size_t j = 0; j < joints_.size(); ++j) {
      const ParsedJoint& joint = joints_[j];
      const std::vector<Dof> reversed(joint.channels.rbegin(), joint.channels.rend());
      int segment = 0;
      if (j == 0) {
        Bone root;
        root.name = "root";
        root.dofs = reversed;
        add_bone(skeleton, names, std::move(root), joint.line);
        skeleton.root_position = joint.offset * metres_per_unit_;
        rotation_bone[0] = 0;
      } else {
        Bone bone;
        const std::string_view asf = table_name(table, joint.name, false);
        bone.name = asf.empty() ? joint.name + ".offset" : std::string(asf);
        bone.parent = rotation_bone[static_cast<std::size_t>(joint.parent)];
        bone.offset = joint.offset * metres_per_unit_;
        segment = add_bone(skeleton, names, std::move(bone), joint.line);
        rotation_bone[j] = segment;
        if (!reversed.empty()) {
          Bone rotation;
          rotation.name = joint.name + ".rotation";
          rotation.parent = segment;
          rotation.dofs = reversed;
          rotation_bone[j] = add_bone(skeleton, names, std::move(rotation), joint.line);
        }
      }
      take.joints.push_back({joint.name, joint.parent, segment});
      for (std::size_t e = 0; e < joint.end_sites.size(); ++e) {
        const std::string_view asf = e == 0 ? table_name(table, joint.name, true) : "";
        Bone end;
        end.name = !asf.empty() ? std::string(asf)
                                : joint.name + ".end" + (e == 0 ? "" : std::to_string(e + 1));
        end.parent = rotation_bone[j];
        end.offset = joint.end_sites[e] * metres_per_unit_;
        add_bone(skeleton, names, std::move(end), joint.line);
      }
    }
    skeleton.number_channels();

    take.layout.hierarchy = std::string(hierarchy_);
    take.layout.frame_time = frame_time_;
    take.layout.file_order.resize(static_cast<std::size_t>(values_));
    for (std::size_t j = 0; j < joints_.size(); ++j) {
      const ParsedJoint& joint = joints_[j];
      const int first = skeleton.bones[static_cast<std::size_t>(rotation_bone[j])].first_channel;
      const auto n = static_cast<int>(joint.channels.size());
      for (int i = 0; i < n; ++i)  // a joint's values are stored reversed (see bvh.hpp)
        take.layout.file_order[static_cast<std::size_t>(joint.first_value + i)] = first + n - 1 - i;
    }

    Motion& motion = take.motion;
    motion.source = source_;
    motion.warnings = warnings_;
    motion.channels.resize(frames_, skeleton.channels);
    for (int f = 0; f < frames_; ++f) {
      const double* file_row =
          rows_.data() + static_cast<std::size_t>(f) * static_cast<std::size_t>(values_);
      for (std::size_t v = 0; v < take.layout.file_order.size(); ++v)
        motion.channels(f, take.layout.file_order[v]) = file_row[v];
    }
    return take;
  }

  std::string_view text_;
  std::string_view hierarchy_;  // text_ up to the MOTION keyword (BvhLayout::hierarchy)
  TextLines lines_;
  std::size_t token_index_ = 0;  // next token of the current line
  std::string source_;
  double metres_per_unit_;
  std::vector<ParsedJoint> joints_;  // file order: parents before children
  std::unordered_map<std::string, int> joint_lines_;  // each joint's name: its ROOT/JOINT line
  int values_ = 0;                   // values per frame line
  int declared_ = 0;                 // 'Frames:'
  int frames_line_ = 0;
  double frame_time_ = 0;
  std::vector<double> rows_;  // frames in file layout
  int frames_ = 0;
  std::vector<std::string> warnings_;
};

}  // namespace

BvhTake parse_bvh(std::string_view text, const std::string& source, double metres_per_unit) {
  if (!(metres_per_unit > 0) || !std::isfinite(metres_per_unit))
    throw std::invalid_argument("metres_per_unit must be positive and finite, got " +
                                std::to_string(metres_per_unit));
  return BvhParser(text, source, metres_per_unit).parse();
}

BvhTake read_bvh(const std::string& path, double metres_per_unit) {
  return parse_bvh(read_text_file(path), path, metres_per_unit);
}

void write_bvh(std::ostream& out, const BvhLayout& layout,
               const Eigen::Ref<const ChannelRows>& rows) {
  const auto values = static_cast<Eigen::Index>(layout.file_order.size());
  if (rows.cols() != values)
    throw std::invalid_argument("write_bvh: " + std::to_string(rows.cols()) +
                                " values a frame for a hierarchy of " + std::to_string(values));
  out << layout.hierarchy << "MOTION\nFrames: " << rows.rows() << "\nFrame Time: ";
  write_shortest(out, layout.frame_time);
  out << '\n';
  for (Eigen::Index frame = 0; frame < rows.rows(); ++frame) {
    for (Eigen::Index v = 0; v < values; ++v) {
      if (v > 0) out << ' ';
      write_shortest(out, rows(frame, layout.file_order[static_cast<std::size_t>(v)]));
    }
    out << '\n';
  }
}

}  // namespace mocapseg
