#include "mocapseg/evaluation.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <string_view>

#include "text_lines.hpp"

namespace mocapseg {
namespace {

// Frames per format-A entry: one label per 0.1 s at 120 fps.
constexpr int kFramesPerEntry = 12;

/// A non-blank line of the file: its tokens (views of the file's text) and its 1-based number,
/// so errors can point at it.
struct Line {
  int number = 0;
  std::vector<std::string_view> tokens;
};

[[noreturn]] void fail(const std::string& path, int line, const std::string& expected) {
  throw std::runtime_error(path + ":" + std::to_string(line) + ": " + expected);
}

/// The file's text; a file that cannot be read fails at line 0, as no line was read.
std::string read_truth_text(const std::string& path) {
  try {
    return read_text_file(path);
  } catch (const ParseError&) {
    throw;  // not text: it already names the file and line
  } catch (const std::runtime_error&) {
    fail(path, 0, "expected a readable truth file");
  }
}

/// The non-blank lines of `text` (CMU files mix CRLF and LF line ends); fails at the last line
/// when there is none.
std::vector<Line> content_lines(const std::string& path, std::string_view text) {
  TextLines lines(text);
  std::vector<Line> content;
  while (lines.next())
    if (!lines.tokens().empty()) content.push_back({lines.number(), lines.tokens()});
  if (content.empty())
    fail(path, std::max(lines.number(), 1),
         "expected label ids or a `subject trial` header, got an empty file");
  return content;
}

// Format B is recognised by shape, not by file name: a `subject trial` header of two integers,
// told by its trial's two digits (CMU numbers trials from 01, as in `86 01`) even with no segment
// line after it, or by the `<label> a b c` line after it. A format-A file of two labels (`86 1`)
// has neither; one whose second label has two digits reads as a header (it would be a 0.2 s take).
bool is_format_b(const std::vector<Line>& lines) {
  const auto& header = lines.front().tokens;
  if (header.size() != 2 || !parse_int(header[0]) || !parse_int(header[1])) return false;
  const bool cmu_trial = header[1].size() >= 2;
  return cmu_trial || (lines.size() > 1 && !parse_int(lines[1].tokens.front()));
}

/// Builds a Truth covering [0, frames) from segment starts (increasing, all > 0), one label per
/// segment and one transition window per boundary (or none). Boundaries at or beyond `frames`
/// are dropped with their segment: that is how a shorter take clips the labels; the last kept
/// segment always runs to frames - 1, which extends it when the take is longer.
Truth make_truth(const std::vector<int>& boundaries, const std::vector<std::string>& labels,
                 const std::vector<Interval>& windows, int frames) {
  Truth truth;
  truth.frames = frames;
  int start = 0;
  for (std::size_t i = 0; i <= boundaries.size(); ++i) {
    const bool last = i == boundaries.size() || boundaries[i] >= frames;
    truth.segments.push_back({start, last ? frames - 1 : boundaries[i] - 1});
    truth.labels.push_back(labels[i]);
    if (last) break;
    if (!windows.empty()) {
      truth.transitions.push_back(
          {std::max(windows[i].start, 0), std::min(windows[i].end, frames - 1)});
    }
    start = boundaries[i];
  }
  return truth;
}

Truth read_format_a(const std::string& path, const std::vector<Line>& lines, int frames) {
  const Line& line = lines.front();
  std::vector<int> ids;
  for (std::string_view token : line.tokens) {
    const auto id = parse_int(token);
    if (!id || *id < 1) {
      fail(path, line.number,
           "expected a positive integer label id for entry " + std::to_string(ids.size() + 1) +
               ", got '" + std::string(token) + "'");
    }
    ids.push_back(*id);
  }
  if (lines.size() > 1)
    fail(path, lines[1].number, "expected a single line of label ids (format A)");
  if (ids.size() > static_cast<std::size_t>(std::numeric_limits<int>::max() / kFramesPerEntry)) {
    fail(path, line.number, "expected fewer label ids than fit in an int frame count");
  }
  const int entries = static_cast<int>(ids.size());
  std::vector<int> boundaries;
  std::vector<std::string> labels{std::to_string(ids.front())};
  for (int t = 1; t < entries; ++t) {
    const auto k = static_cast<std::size_t>(t);
    if (ids[k] == ids[k - 1]) continue;
    boundaries.push_back(kFramesPerEntry * t);  // entry t (0-based) starts at frame 12 t
    labels.push_back(std::to_string(ids[k]));
  }
  return make_truth(boundaries, labels, {}, frames > 0 ? frames : kFramesPerEntry * entries);
}

/// One `<label> a b c` line of format B, already checked for a <= b <= c.
struct RowB {
  std::string label;
  int a = 0, b = 0, c = 0;
};

RowB parse_row_b(const std::string& path, const Line& line) {
  const auto& tokens = line.tokens;
  if (tokens.size() != 4) fail(path, line.number, "expected `<label> a b c`");
  int values[3] = {};
  for (std::size_t i = 0; i < 3; ++i) {
    const auto value = parse_int(tokens[i + 1]);
    if (!value || *value < 1) {
      fail(path, line.number, "expected a positive integer frame, got '" +
                                  std::string(tokens[i + 1]) + "'");
    }
    values[i] = *value;
  }
  RowB row{std::string(tokens[0]), values[0], values[1], values[2]};
  if (row.a > row.b || row.b > row.c) fail(path, line.number, "expected a <= b <= c");
  return row;
}

Truth read_format_b(const std::string& path, const std::vector<Line>& lines, int frames) {
  if (lines.size() == 1) {
    fail(path, lines.front().number,
         "expected `<label> a b c` segment lines after the `subject trial` header, got none: the "
         "file has no segments");
  }
  std::vector<RowB> rows;
  for (std::size_t i = 1; i < lines.size(); ++i) {  // after the header
    RowB row = parse_row_b(path, lines[i]);
    if (!rows.empty() && row.b <= rows.back().b) {
      fail(path, lines[i].number, "expected b to increase from line to line");
    }
    rows.push_back(std::move(row));
  }
  const RowB& end = rows.back();
  if (end.a != end.b || end.b != end.c) {
    fail(path, lines.back().number, "expected a = b = c = frame count on the last line");
  }
  // 1-based "segment ends at b" makes 0-based b the first frame of the next segment, and the
  // 1-based window [a, c] the 0-based [a - 1, c - 1].
  std::vector<int> boundaries;
  std::vector<std::string> labels;
  std::vector<Interval> windows;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    labels.push_back(rows[i].label);
    if (i + 1 == rows.size()) break;
    boundaries.push_back(rows[i].b);
    windows.push_back({rows[i].a - 1, rows[i].c - 1});
  }
  return make_truth(boundaries, labels, windows, frames > 0 ? frames : end.b);
}

/// Throws unless `segments` are non-empty intervals covering [0, frames) in order.
void check_cover(const std::vector<Interval>& segments, int frames, const char* what) {
  const std::string name(what);
  if (segments.empty()) throw std::invalid_argument(name + ": no segments");
  int next = 0;
  for (const Interval& segment : segments) {
    if (segment.start != next || segment.empty()) {
      throw std::invalid_argument(name + ": segment [" + std::to_string(segment.start) + ", " +
                                  std::to_string(segment.end) + "] should start at frame " +
                                  std::to_string(next) + " and not be empty");
    }
    next = segment.end + 1;
  }
  if (next != frames) {
    throw std::invalid_argument(name + ": segments end at frame " + std::to_string(next - 1) +
                                ", expected " + std::to_string(frames - 1));
  }
}

double ratio(int numerator, int denominator) {
  return static_cast<double>(numerator) / static_cast<double>(denominator);
}

/// A truth and a detected segment sharing `frames` > 0 frames.
struct Overlap {
  int truth = 0;
  int detected = 0;
  int frames = 0;
};

// Both lists tile the same frame range in order, so a merge visits every overlapping pair once:
// at most truth.size() + detected.size() - 1 pairs, in increasing order of both indices.
std::vector<Overlap> overlaps(const std::vector<Interval>& truth,
                              const std::vector<Interval>& detected) {
  std::vector<Overlap> pairs;
  std::size_t i = 0, j = 0;
  while (i < truth.size() && j < detected.size()) {
    const int shared = std::min(truth[i].end, detected[j].end) -
                       std::max(truth[i].start, detected[j].start) + 1;
    if (shared > 0) pairs.push_back({static_cast<int>(i), static_cast<int>(j), shared});
    const int truth_end = truth[i].end;
    if (truth_end <= detected[j].end) ++i;
    if (detected[j].end <= truth_end) ++j;
  }
  return pairs;
}

/// For each truth segment, the pair with its most overlapping detected segment (ties: the earlier
/// detected segment, as pairs arrive in detected order and only a strictly larger overlap wins).
std::vector<Overlap> best_per_truth(const std::vector<Overlap>& pairs, std::size_t truth_count) {
  std::vector<Overlap> best(truth_count, Overlap{0, -1, 0});
  for (const Overlap& pair : pairs) {
    Overlap& current = best[static_cast<std::size_t>(pair.truth)];
    if (pair.frames > current.frames) current = pair;
  }
  return best;
}

/// For each detected segment, the pair with its most overlapping truth segment (ties: earlier).
std::vector<Overlap> best_per_detected(const std::vector<Overlap>& pairs,
                                       std::size_t detected_count) {
  std::vector<Overlap> best(detected_count, Overlap{-1, 0, 0});
  for (const Overlap& pair : pairs) {
    Overlap& current = best[static_cast<std::size_t>(pair.detected)];
    if (pair.frames > current.frames) current = pair;
  }
  return best;
}

SegmentError segment_error(const Overlap& best, const Interval& truth_segment,
                           const std::vector<Interval>& detected) {
  SegmentError error;
  error.truth_index = best.truth;
  error.matched_index = best.detected;
  const int length = truth_segment.length();
  error.missed = detected[static_cast<std::size_t>(best.detected)].length() - best.frames;
  error.redundant = length - best.frames;
  error.error_rate = ratio(error.missed + error.redundant, length);
  return error;
}

void fill_error_rates(Evaluation& result, const std::vector<Overlap>& best_truth,
                      const std::vector<Interval>& detected, const Truth& truth) {
  double sum = 0;
  for (std::size_t i = 0; i < best_truth.size(); ++i) {
    result.segment_errors.push_back(segment_error(best_truth[i], truth.segments[i], detected));
    const double rate = result.segment_errors.back().error_rate;
    result.max_error_rate = std::max(result.max_error_rate, rate);
    sum += rate;
  }
  result.mean_error_rate = sum / static_cast<double>(best_truth.size());
}

// One-to-one: a detected segment chosen by several truth segments counts only for the one it
// overlaps most (ties: the earlier truth segment); the others keep no detected segment at all,
// so a single long detection cannot be credited for every behaviour it spans.
double frame_accuracy(const std::vector<Overlap>& best_truth, std::size_t detected_count,
                      int frames) {
  std::vector<int> credited(detected_count, 0);
  for (const Overlap& pair : best_truth) {
    int& frames_credited = credited[static_cast<std::size_t>(pair.detected)];
    frames_credited = std::max(frames_credited, pair.frames);
  }
  int correct = 0;
  for (int value : credited) correct += value;
  return ratio(correct, frames);
}

/// in_window[f + 1] - in_window[g] = transition-window frames in [g, f] (windows may overlap).
std::vector<int> window_prefix(const std::vector<Interval>& windows, int frames) {
  std::vector<char> inside(static_cast<std::size_t>(frames), 0);
  for (const Interval& window : windows) {
    for (int f = std::max(window.start, 0); f <= std::min(window.end, frames - 1); ++f) {
      inside[static_cast<std::size_t>(f)] = 1;
    }
  }
  std::vector<int> prefix(inside.size() + 1, 0);
  for (std::size_t f = 0; f < inside.size(); ++f) prefix[f + 1] = prefix[f] + inside[f];
  return prefix;
}

void fill_coverage(Evaluation& result, const std::vector<Overlap>& best_detected,
                   const std::vector<Interval>& detected, const Truth& truth) {
  const std::vector<int> windowed = window_prefix(truth.transitions, truth.frames);
  int strict = 0, tolerant = 0;
  for (const Overlap& pair : best_detected) {
    const Interval& d = detected[static_cast<std::size_t>(pair.detected)];
    const Interval& t = truth.segments[static_cast<std::size_t>(pair.truth)];
    const int first = std::max(d.start, t.start), last = std::min(d.end, t.end);
    strict += pair.frames;
    tolerant += pair.frames - (windowed[static_cast<std::size_t>(last) + 1] -
                               windowed[static_cast<std::size_t>(first)]);
  }
  const int outside = truth.frames - windowed.back();
  result.coverage_strict = ratio(strict, truth.frames);
  // Every frame inside a window: nothing left to get wrong, as with the empty boundary sets.
  result.coverage_tolerant = outside > 0 ? ratio(tolerant, outside) : 1.0;
}

}  // namespace

Truth read_truth(const std::string& path, int frames) {
  if (frames < 0) throw std::invalid_argument("read_truth: negative frame count");
  const std::string text = read_truth_text(path);
  const std::vector<Line> lines = content_lines(path, text);
  return is_format_b(lines) ? read_format_b(path, lines, frames)
                            : read_format_a(path, lines, frames);
}

// Greedy on sorted lists is optimal for the maximum number of pairs. Take the smallest unmatched
// detected d and truth t. If d < t - tol, d can match no truth (every remaining one is >= t), so
// drop it; symmetrically drop t if t < d - tol. Otherwise |d - t| <= tol and some maximum
// matching pairs d with t: if an optimal matching has d-t' and d'-t instead (t' >= t, d' >= d),
// then d' >= d >= t' - tol and d' <= t + tol <= t' + tol, so swapping to d-t, d'-t' keeps the
// count; if only one of d, t is matched, re-pairing it with the other keeps the count; if neither
// is, adding d-t increases it. Duplicates need no special case: each copy is matched at most once.
BoundaryScore score_boundaries(const std::vector<int>& detected, const std::vector<int>& truth,
                               int tolerance) {
  if (tolerance < 0) throw std::invalid_argument("score_boundaries: negative tolerance");
  std::vector<int> d = detected, t = truth;
  std::sort(d.begin(), d.end());
  std::sort(t.begin(), t.end());
  BoundaryScore score;
  score.tolerance = tolerance;
  score.detected = static_cast<int>(d.size());
  score.truth = static_cast<int>(t.size());
  std::size_t i = 0, j = 0;
  double offsets = 0;
  while (i < d.size() && j < t.size()) {
    // Compared in 64 bits: frames near INT_MAX must not overflow d - t.
    const long long gap = static_cast<long long>(d[i]) - t[j];
    if (gap < -tolerance) {
      ++i;
    } else if (gap > tolerance) {
      ++j;
    } else {
      ++score.matched;
      offsets += static_cast<double>(gap < 0 ? -gap : gap);
      ++i;
      ++j;
    }
  }
  score.mean_offset = score.matched > 0 ? offsets / score.matched : 0.0;
  // Nothing detected is never wrong (precision 1); nothing to find is always found (recall 1).
  score.precision = d.empty() ? 1.0 : ratio(score.matched, score.detected);
  score.recall = t.empty() ? 1.0 : ratio(score.matched, score.truth);
  const double sum = score.precision + score.recall;
  score.f1 = sum > 0 ? 2 * score.precision * score.recall / sum : 0.0;
  return score;
}

int frame_at_120_fps(int frame, double fps) { return rescale_frame(frame, fps, kCmuFps); }

Truth truth_at_rate(const Truth& truth, int frames, double fps) {
  const auto at_rate = [fps](int frame) { return frames_at_rate(frame, fps); };
  check_frame_rate(fps);  // also with no segment to scale
  Truth scaled;
  scaled.frames = frames;
  for (std::size_t i = 0; i < truth.segments.size(); ++i) {
    const bool last = i + 1 == truth.segments.size();
    const Interval segment{at_rate(truth.segments[i].start),
                           last ? frames - 1 : at_rate(truth.segments[i + 1].start) - 1};
    if (segment.empty()) continue;
    scaled.segments.push_back(segment);
    if (i < truth.labels.size()) scaled.labels.push_back(truth.labels[i]);
  }
  for (const Interval& t : truth.transitions)
    scaled.transitions.push_back({at_rate(t.start), at_rate(t.end)});
  return scaled;
}

std::vector<Interval> segments_at_120_fps(const std::vector<Interval>& segments, int frames,
                                         double fps) {
  if (fps == kCmuFps) return segments;
  std::vector<int> boundaries = boundaries_from_segments(segments);
  for (int& b : boundaries) b = frame_at_120_fps(b, fps);
  return segments_from_boundaries(boundaries, frame_at_120_fps(frames, fps));
}

Evaluation evaluate(const std::vector<Interval>& detected, const Truth& truth) {
  if (truth.frames <= 0) throw std::invalid_argument("evaluate: truth has no frames");
  check_cover(truth.segments, truth.frames, "evaluate: truth");
  check_cover(detected, truth.frames, "evaluate: detected");
  Evaluation result;
  const std::vector<int> found = boundaries_from_segments(detected);
  const std::vector<int> expected = boundaries_from_segments(truth.segments);
  result.at_60 = score_boundaries(found, expected, 60);
  result.at_120 = score_boundaries(found, expected, 120);
  const std::vector<Overlap> pairs = overlaps(truth.segments, detected);
  const std::vector<Overlap> best_truth = best_per_truth(pairs, truth.segments.size());
  fill_error_rates(result, best_truth, detected, truth);
  result.frame_accuracy = frame_accuracy(best_truth, detected.size(), truth.frames);
  fill_coverage(result, best_per_detected(pairs, detected.size()), detected, truth);
  return result;
}

}  // namespace mocapseg
