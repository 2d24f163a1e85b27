#include "commands.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <set>
#include <vector>

#include "mocapseg/evaluation.hpp"
#include "mocapseg/percentile.hpp"
#include "mocapseg/report.hpp"
#include "mocapseg/segmenter.hpp"
#include "mocapseg/sinks/event_line.hpp"
#include "mocapseg/streaming.hpp"
#include "mocapseg/svg_plot.hpp"
#include "options.hpp"
#include "takes.hpp"

namespace mocapseg::cli {

namespace {

struct SegmentCommand {
  TakeOptions take;
  SegmenterOptions segmenter;
  std::string format = "json";
  std::string svg;
  std::string truth;
  std::string clips;

  void add_to(CLI::App& app) {
    CLI::App* c = app.add_subcommand("segment", "segment one take offline, print JSON or CSV");
    add_take_options(*c, take);
    segmenter.add_to(*c);
    c->add_option("--format", format, "json | csv")
        ->check(CLI::IsMember({"json", "csv"}))->capture_default_str();
    c->add_option("--svg", svg,
                  "also draw the detector's score and threshold, both CCFs, regions and "
                  "boundaries to this SVG file");
    c->add_option("--truth", truth, "human labels to draw in the SVG")->check(CLI::ExistingFile);
    add_clips_option(*c, clips);
    c->callback([this] { run(); });
  }

  void run() const {
    const LoadedTake loaded = load_take(take);
    const SegmenterParams params = segmenter.params();
    const Segmentation result = segment_take(loaded.features, at_frame_rate(params, loaded.fps));
    // The segmentation first: a figure or a clip that cannot be written does not lose it.
    if (format == "csv") {
      write_segments_csv(std::cout, loaded.name, result.segments);
    } else {
      std::cout << json_text(segmentation_json(loaded.name, loaded.fps, result, to_json(params)))
                << '\n';
    }
    std::cout.flush();
    if (!svg.empty()) write_figure(loaded, params.method, result);
    if (!clips.empty()) write_take_clips(clips, loaded, result.segments);
  }

  void write_figure(const LoadedTake& loaded, Method method, const Segmentation& result) const {
    PlotOptions plot;
    plot.title = loaded.name + (result.score.size() > 0 ? ": detector score, " : ": ") +
                 "angle and distance CCFs, regions and boundaries";
    plot.fps = loaded.fps;
    Truth labels;
    if (!truth.empty()) {
      labels = truth_at_rate(read_truth(truth, frame_at_120_fps(result.frames, loaded.fps)),
                             result.frames, loaded.fps);
      plot.truth = &labels;
    }
    if (result.score.size() > 0)  // the detector's own evidence, beside the CCFs
      plot.extra.push_back({score_label(method), result.score, result.threshold});
    write_svg_file(svg, result, plot);
  }
};

nlohmann::json evaluation_json(const std::string& take, const Evaluation& e, int segments) {
  const auto boundary = [](const BoundaryScore& b) {
    return nlohmann::json{{"tolerance", b.tolerance}, {"precision", b.precision},
                          {"recall", b.recall},       {"f1", b.f1},
                          {"detected", b.detected},   {"truth", b.truth},
                          {"matched", b.matched},     {"mean_offset", b.mean_offset}};
  };
  nlohmann::json errors = nlohmann::json::array();
  for (const SegmentError& s : e.segment_errors) errors.push_back(s.error_rate);
  return {{"take", take},
          {"segments", segments},
          {"at_60", boundary(e.at_60)},
          {"at_120", boundary(e.at_120)},
          {"error_rates", errors},
          {"max_error_rate", e.max_error_rate},
          {"mean_error_rate", e.mean_error_rate},
          {"frame_accuracy", e.frame_accuracy},
          {"coverage_strict", e.coverage_strict},
          {"coverage_tolerant", e.coverage_tolerant}};
}

/// The table of `eval`: a row per take and their mean; with --tol, a last column of F1 at it.
void print_table(const nlohmann::json& rows, int tolerance) {
  std::printf("%-8s %4s %7s %7s %7s %7s %7s %7s %7s", "take", "segs", "F1@60", "F1@120", "maxER",
              "meanER", "cov", "covTol", "|d|@60");
  if (tolerance > 0) std::printf(" %7s", ("F1@" + std::to_string(tolerance)).c_str());
  std::printf("\n");
  double f60 = 0, f120 = 0, max_er = 0, mean_er = 0, cov = 0, cov_tol = 0, offset = 0, f_tol = 0;
  for (const auto& r : rows) {
    std::printf("%-8s %4d %7.3f %7.3f %7.3f %7.3f %7.3f %7.3f %7.1f",
                r["take"].get<std::string>().c_str(), r["segments"].get<int>(),
                r["at_60"]["f1"].get<double>(), r["at_120"]["f1"].get<double>(),
                r["max_error_rate"].get<double>(), r["mean_error_rate"].get<double>(),
                r["coverage_strict"].get<double>(), r["coverage_tolerant"].get<double>(),
                r["at_60"]["mean_offset"].get<double>());
    if (tolerance > 0) {
      std::printf(" %7.3f", r["at_tol"]["f1"].get<double>());
      f_tol += r["at_tol"]["f1"].get<double>();
    }
    std::printf("\n");
    f60 += r["at_60"]["f1"].get<double>();
    f120 += r["at_120"]["f1"].get<double>();
    max_er += r["max_error_rate"].get<double>();
    mean_er += r["mean_error_rate"].get<double>();
    cov += r["coverage_strict"].get<double>();
    cov_tol += r["coverage_tolerant"].get<double>();
    offset += r["at_60"]["mean_offset"].get<double>();
  }
  const double n = static_cast<double>(rows.size());
  std::printf("%-8s %4s %7.3f %7.3f %7.3f %7.3f %7.3f %7.3f %7.1f", "mean", "", f60 / n,
              f120 / n, max_er / n, mean_er / n, cov / n, cov_tol / n, offset / n);
  if (tolerance > 0) std::printf(" %7.3f", f_tol / n);
  std::printf("\n");
}

struct EvalCommand {
  TakeOptions take;
  SegmenterOptions segmenter;
  std::string truth;
  std::string suite;
  std::string format = "table";
  int tolerance = 0;

  void add_to(CLI::App& app) {
    CLI::App* c = app.add_subcommand(
        "eval", "score segmentations against human labels: a JSON segmentation on stdin, one take "
                "(--asf/--amc or --bvh) or every take of a --suite");
    add_take_options(*c, take);
    segmenter.add_to(*c);
    c->add_option("--truth", truth, "human labels (format A or B)")->check(CLI::ExistingFile);
    c->add_option("--suite", suite, "file of 'ASF AMC TRUTH' lines")->check(CLI::ExistingFile);
    c->add_option("--tol", tolerance, "an extra boundary tolerance to report, frames")
        ->check(kFrames);
    c->add_option("--format", format, "table | json")
        ->check(CLI::IsMember({"table", "json"}))->capture_default_str();
    c->callback([this] { run(); });
  }

  /// Labels much longer or shorter than the take are likely another take's: they are scored as
  /// clipped or extended to it (read_truth), and the user is told. 0.5 s of slack: format A
  /// labels 0.1 s at a time and covers up to 12 frames past the take's end.
  static void warn_if_labels_differ_in_length(const std::string& truth_path, int labelled,
                                              const std::string& name, int take_frames) {
    if (std::abs(labelled - take_frames) <= 60) return;
    std::cerr << "mocapseg: eval: " << truth_path << " labels " << labelled
              << " frames (at 120 fps) and take " << name << " has " << take_frames
              << ": scored against the labels of its frames; are they this take's?\n";
  }

  /// Scores a segmentation of a take at `fps` in the 120-fps frames of the truth formats.
  nlohmann::json score(const std::string& name, const std::vector<Interval>& take_segments,
                       int frames, double fps, const std::string& truth_path) const {
    const std::vector<Interval> segments = segments_at_120_fps(take_segments, frames, fps);
    const int take_frames = frame_at_120_fps(frames, fps);
    const Truth labels = read_truth(truth_path, take_frames);
    warn_if_labels_differ_in_length(truth_path, read_truth(truth_path, 0).frames, name,
                                    take_frames);
    nlohmann::json row = evaluation_json(name, evaluate(segments, labels),
                                         static_cast<int>(segments.size()));
    if (tolerance > 0) {
      const BoundaryScore extra = score_boundaries(boundaries_from_segments(segments),
                                                   boundaries_from_segments(labels.segments),
                                                   tolerance);
      row["at_tol"] = {{"tolerance", tolerance}, {"f1", extra.f1},
                       {"precision", extra.precision}, {"recall", extra.recall}};
    }
    return row;
  }

  nlohmann::json score_take(const TakeOptions& options, const std::string& truth_path) const {
    const LoadedTake loaded = load_take(options);
    const Segmentation result =
        segment_take(loaded.features, at_frame_rate(segmenter.params(), loaded.fps));
    return score(loaded.name, result.segments, result.frames, loaded.fps, truth_path);
  }

  static constexpr const char* kWhatEvalReads =
      "eval reads the JSON of `segment` or the JSON Lines of `stream`";

  /// stdin holds either one segmentation object (`segment`) or JSON Lines events (`stream`):
  /// then the `end` line's segments are scored and the events' delays summarised. `params`
  /// becomes the parameters the input records (null when it records none).
  nlohmann::json score_stdin(nlohmann::json& params) const {
    try {
      return score_events(read_stdin_json(), params);
    } catch (const nlohmann::json::exception& e) {  // a field of the wrong type
      const std::string what = e.what();            // "[json.exception.type_error.302] ..."
      throw std::runtime_error("stdin: " + what.substr(what.find(']') + 2));
    }
  }

  nlohmann::json score_events(const std::vector<nlohmann::json>& lines,
                              nlohmann::json& params) const {
    const bool one_object = lines.size() == 1 && !lines[0].contains("type");
    const auto end = one_object
                         ? lines.begin()
                         : std::find_if(lines.begin(), lines.end(), [](const nlohmann::json& j) {
                             return j.value("type", "") == "end";
                           });
    if (end == lines.end())
      throw std::runtime_error("stdin: no segmentation object and no 'end' event: " +
                               std::string(kWhatEvalReads));
    const StdinSegmentation input = read_segmentation(*end);
    params = end->value("params", nlohmann::json());
    nlohmann::json row = score(input.take, input.segments, input.frames, input.fps, truth);
    if (!one_object)
      row["delay"] = {{"provisional", delay_summary(lines, "provisional", input.fps)},
                      {"refined", delay_summary(lines, "refined", input.fps)}};
    return row;
  }

  /// Every JSON value on stdin, one per line, or one pretty-printed object over all of it.
  static std::vector<nlohmann::json> read_stdin_json() {
    std::vector<nlohmann::json> lines;
    std::string line;
    for (int number = 1; std::getline(std::cin, line); ++number) {
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      const nlohmann::json value = nlohmann::json::parse(line, nullptr, false);
      if (value.is_discarded() && lines.empty()) break;  // pretty-printed: parse it whole below
      if (!value.is_object())
        throw std::runtime_error("stdin:" + std::to_string(number) + ": not a JSON object: " +
                                 kWhatEvalReads);
      lines.push_back(value);
    }
    if (!lines.empty()) return lines;
    std::string rest((std::istreambuf_iterator<char>(std::cin)), {});
    const nlohmann::json whole = nlohmann::json::parse(line + '\n' + rest, nullptr, false);
    if (!whole.is_object())
      throw std::runtime_error("stdin: not a JSON object: " + std::string(kWhatEvalReads));
    return {whole};
  }

  struct StdinSegmentation {
    std::string take;
    std::vector<Interval> segments;
    int frames = 0;
    double fps = kCmuFps;
  };

  /// A segmentation object or `end` event, its fields checked: errors name stdin and the field.
  static StdinSegmentation read_segmentation(const nlohmann::json& object) {
    try {
      StdinSegmentation input;
      const nlohmann::json take = object.value("take", nlohmann::json("stdin"));
      if (!take.is_string()) throw std::invalid_argument("take must be a string");
      input.take = take.get<std::string>();
      if (!object.contains("frames")) throw std::invalid_argument("no \"frames\" count");
      input.frames = frame_from_json(object["frames"], "frames", 1);
      const nlohmann::json fps = object.value("fps", nlohmann::json(kCmuFps));
      if (!fps.is_number() || !(fps.get<double>() > 0) || fps.get<double>() > kMaxFrameRate)
        throw std::invalid_argument("fps must be a frame rate above 0 and at most " +
                                    std::to_string(static_cast<int>(kMaxFrameRate)) + ", got " +
                                    json_text(fps));
      input.fps = fps.get<double>();
      input.segments = segments_from_json(object);
      return input;
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(std::string("stdin: ") + e.what());
    }
  }
  /// Delays in the take's frames, and in seconds at its `fps`.
  static nlohmann::json delay_summary(const std::vector<nlohmann::json>& events,
                                      const std::string& type, double fps) {
    // A boundary's delay is to its first event of the type: a revision (a later refined event
    // of the same id) is counted apart.
    std::vector<int> delays;
    std::set<int> seen;
    int revisions = 0;
    for (const auto& e : events) {
      if (e.value("type", "") != type) continue;
      if (!seen.insert(event_field(e, "id")).second) {
        ++revisions;
        continue;
      }
      delays.push_back(event_field(e, "emitted_at") - event_field(e, "frame"));
    }
    if (delays.empty()) return {{"count", 0}};
    const int median = percentile(delays, 0.5), p90 = percentile(delays, 0.9);
    const int max = *std::max_element(delays.begin(), delays.end());
    return {{"count", delays.size()}, {"revisions", revisions}, {"median_frames", median},
            {"p90_frames", p90},      {"max_frames", max},      {"median_s", median / fps},
            {"p90_s", p90 / fps},     {"max_s", max / fps}};
  }

  /// A boundary event's frame number or id, checked as read_segmentation checks its fields.
  static int event_field(const nlohmann::json& event, const std::string& key) {
    try {
      if (!event.contains(key)) throw std::invalid_argument("no \"" + key + "\"");
      return frame_from_json(event[key], key);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error("stdin: a " + event.value("type", std::string()) +
                               " event: " + e.what());
    }
  }

  void run() const {
    nlohmann::json rows = nlohmann::json::array();
    if (suite.empty() && truth.empty())
      throw CLI::ValidationError("eval needs --truth (or --suite)");
    // The parameters of what was scored: the input's own for a segmentation on stdin.
    nlohmann::json params = to_json(segmenter.params());
    if (suite.empty() && !take.given()) {
      rows.push_back(score_stdin(params));
    } else {
      for (const SuiteEntry& entry : selected_takes(take, truth, suite, true, "eval"))
        rows.push_back(score_take(entry.take, entry.truth));
    }
    if (format == "json") {
      std::cout << json_text(nlohmann::json{{"takes", rows}, {"params", params}}, 2) << '\n';
    } else {
      print_table(rows, tolerance);
    }
  }
};

nlohmann::json event_json(const BoundaryEvent& e) {
  return {{"type", to_string(e.type)},
          {"id", e.id},
          {"frame", e.frame},
          {"emitted_at", e.emitted_at},
          {"pending", {e.pending.start, e.pending.end}}};
}

struct StreamCommand {
  TakeOptions take;
  SegmenterOptions segmenter;
  StreamParams stream;
  std::string clips;

  void add_to(CLI::App& app) {
    CLI::App* c = app.add_subcommand(
        "stream", "run a take through the streaming segmenter as fast as possible; JSON Lines "
                  "events on stdout");
    add_take_options(*c, take);
    segmenter.add_to(*c);
    add_stream_options(*c, stream);
    add_clips_option(*c, clips);
    c->callback([this] { run(); });
  }

  void run() {
    const LoadedTake loaded = load_take(take);
    stream.segmenter = segmenter.params();
    StreamingSegmenter segmenter_stream(loaded.skeleton, at_frame_rate(stream, loaded.fps));
    for (int t = 0; t < loaded.motion.frames(); ++t) {
      const Frame frame{loaded.motion.channels.row(t).data(), t, t / loaded.fps};
      for (const BoundaryEvent& e : segmenter_stream.push(frame))
        std::cout << json_text(event_json(e)) << '\n';
    }
    for (const BoundaryEvent& e : segmenter_stream.finish()) {
      if (e.type != EventType::end) {
        std::cout << json_text(event_json(e)) << '\n';
        continue;
      }
      std::cout << sinks::end_line({loaded.name, segmenter_stream.frames(), loaded.fps,
                                    segmenter_stream.segments(), 0, to_json(stream)})
                << '\n';
    }
    report_clipped_refinements(std::cerr, loaded.name, segmenter_stream.refinements_clipped(),
                               stream.history);
    if (!clips.empty()) write_take_clips(clips, loaded, segmenter_stream.segments());
  }
};

}  // namespace

void register_commands(CLI::App& app) {
  // CLI11 keeps pointers to the commands' fields: they live as long as the process.
  static SegmentCommand segment;
  static EvalCommand eval;
  static StreamCommand stream;
  segment.add_to(app);
  eval.add_to(app);
  stream.add_to(app);
}

}  // namespace mocapseg::cli
