#include "mocapseg/svg_plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string_view>

#include "mocapseg/evaluation.hpp"

namespace mocapseg {

namespace {

// Layout, pixels.
constexpr double kLeft = 56;          // room for the y tick labels
constexpr double kRight = 16;
constexpr double kLegendTop = 46;     // first legend row's baseline, below the title
constexpr double kLegendRow = 18;
constexpr double kAxisAbove = 38;     // from the last legend row to the first panel: seconds axis
constexpr double kCcfHeight = 180;
constexpr double kCcfPad = 6;         // CCF units above 180 and below 0
constexpr double kExtraHeight = 120;
constexpr double kTruthHeight = 34;
constexpr double kGap = 12;
constexpr double kBottom = 46;        // frame tick labels and axis title below
constexpr int kMaxBuckets = 1000;     // min and max per bucket: at most ~2000 points per curve
constexpr double kCharWidth = 6.6;    // estimated width of one 11-12 px character

constexpr const char* kAngleColour = "#1f5fa8";
constexpr const char* kDistanceColour = "#2a8a3a";
constexpr const char* kExtraColour = "#7b3fa0";
constexpr const char* kThresholdColour = "#c0392b";
constexpr const char* kConfidenceFill = "#4a78b5";
constexpr double kConfidenceOpacity = 0.08;
constexpr const char* kPendingFill = "#f28e1c";
constexpr double kPendingOpacity = 0.35;
constexpr const char* kBoundaryColour = "#1a1a1a";
constexpr const char* kProvisionalColour = "#555555";
constexpr const char* kGridColour = "#e3e3e3";
constexpr const char* kTextColour = "#222222";

// Pastel palette for truth labels (first appearance order).
constexpr const char* kLabelColours[] = {"#aec7e8", "#ffbb78", "#98df8a", "#ff9896", "#c5b0d5",
                                         "#c49c94", "#f7b6d2", "#dbdb8d", "#9edae5", "#c7c7c7"};

/// Fixed one-decimal formatting, never "-0.0".
std::string num(double value) {
  if (!std::isfinite(value)) value = 0;
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.1f", value);
  std::string text = buffer;
  if (text == "-0.0") text = "0.0";
  return text;
}

std::string fixed(double value, int decimals) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, value);
  std::string text = buffer;
  if (text.find_first_not_of("-0.") == std::string::npos && text[0] == '-') text.erase(0, 1);
  return text;
}

std::string escape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default:
        // Control characters other than tab/newline are not allowed in XML 1.0.
        if (static_cast<unsigned char>(c) < 0x20 && c != '\t' && c != '\n') out += ' ';
        else out += c;
    }
  }
  return out;
}

double text_width(std::string_view text) { return kCharWidth * static_cast<double>(text.size()); }

/// A "nice" step (1, 2 or 5 times a power of ten) giving about `target` intervals over `span`.
double nice_step(double span, double target) {
  if (!(span > 0) || !(target > 0)) return 1;
  const double raw = span / target;
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  const double scaled = raw / power;
  const double factor = scaled < 1.5 ? 1 : scaled < 3.5 ? 2 : scaled < 7.5 ? 5 : 10;
  return factor * power;
}

/// Decimals needed to print multiples of `step` exactly enough.
int step_decimals(double step) {
  if (step >= 1) return 0;
  return std::clamp(static_cast<int>(std::ceil(-std::log10(step) - 1e-9)), 0, 6);
}

struct XAxis {
  double left = kLeft;
  double width = 0;
  int frames = 1;
  [[nodiscard]] double x(double frame) const {
    return left + width * frame / static_cast<double>(frames);
  }
  [[nodiscard]] double right() const { return left + width; }
};

struct Panel {
  double top = 0, height = 0;
  double ymin = 0, ymax = 1;
  [[nodiscard]] double y(double value) const {
    return top + height * (ymax - value) / (ymax - ymin);
  }
  [[nodiscard]] double bottom() const { return top + height; }
};

/// A run of finite values [begin, end) decimated to at most 2 points per bucket, in frame order.
void append_run(std::ostringstream& points, const Eigen::VectorXd& values, Eigen::Index begin,
                Eigen::Index end, Eigen::Index buckets, const XAxis& axis, const Panel& panel) {
  const auto point = [&](Eigen::Index i) {
    points << num(axis.x(static_cast<double>(i))) << ',' << num(panel.y(values[i])) << ' ';
  };
  const Eigen::Index length = end - begin;
  if (length <= 2 * buckets) {
    for (Eigen::Index i = begin; i < end; ++i) point(i);
    return;
  }
  for (Eigen::Index b = 0; b < buckets; ++b) {
    const Eigen::Index from = begin + length * b / buckets;
    const Eigen::Index to = begin + length * (b + 1) / buckets;
    Eigen::Index low = from, high = from;
    for (Eigen::Index i = from + 1; i < to; ++i) {
      if (values[i] < values[low]) low = i;
      if (values[i] > values[high]) high = i;
    }
    if (low == high) {
      point(low);
    } else {
      point(std::min(low, high));
      point(std::max(low, high));
    }
  }
}

/// The curve as one or more polylines (one per run of finite values).
void write_curve(std::ostream& out, const Eigen::VectorXd& values, int frames, const XAxis& axis,
                 const Panel& panel, const char* colour, const std::string& cls) {
  const Eigen::Index n = std::min<Eigen::Index>(values.size(), frames);
  const Eigen::Index buckets =
      std::clamp<Eigen::Index>(static_cast<Eigen::Index>(axis.width), 1, kMaxBuckets);
  Eigen::Index i = 0;
  while (i < n) {
    while (i < n && !std::isfinite(values[i])) ++i;
    const Eigen::Index begin = i;
    while (i < n && std::isfinite(values[i])) ++i;
    if (i == begin) break;
    // A run's share of the buckets follows its share of the frames.
    const Eigen::Index run_buckets = std::max<Eigen::Index>(1, buckets * (i - begin) / std::max<Eigen::Index>(n, 1));
    std::ostringstream points;
    append_run(points, values, begin, i, run_buckets, axis, panel);
    std::string text = points.str();
    if (!text.empty()) text.pop_back();
    out << "<polyline class=\"" << cls << "\" fill=\"none\" stroke=\"" << colour
        << "\" stroke-width=\"1.3\" stroke-linejoin=\"round\" points=\"" << text << "\"/>\n";
  }
}

void write_text(std::ostream& out, double x, double y, std::string_view text,
                const char* anchor = "start", double size = 11, const char* extra = "") {
  out << "<text x=\"" << num(x) << "\" y=\"" << num(y) << "\" font-size=\"" << num(size)
      << "\" text-anchor=\"" << anchor << "\"" << extra << ">" << escape(text) << "</text>\n";
}

void write_vline(std::ostream& out, double x, double top, double bottom, const char* colour,
                 double width, const std::string& cls = "", const char* dash = nullptr) {
  out << "<line";
  if (!cls.empty()) out << " class=\"" << cls << "\"";
  out << " x1=\"" << num(x) << "\" y1=\"" << num(top) << "\" x2=\"" << num(x) << "\" y2=\""
      << num(bottom) << "\" stroke=\"" << colour << "\" stroke-width=\"" << num(width) << "\"";
  if (dash != nullptr) out << " stroke-dasharray=\"" << dash << "\"";
  out << "/>\n";
}

void write_rect(std::ostream& out, const std::string& cls, double x, double y, double w, double h,
                const char* fill, double opacity) {
  out << "<rect";
  if (!cls.empty()) out << " class=\"" << cls << "\"";
  out << " x=\"" << num(x) << "\" y=\"" << num(y) << "\" width=\"" << num(std::max(w, 0.0))
      << "\" height=\"" << num(std::max(h, 0.0)) << "\" fill=\"" << fill << "\"";
  if (opacity < 1) out << " fill-opacity=\"" << fixed(opacity, 2) << "\"";
  out << "/>\n";
}

/// Vertical grid at the frame ticks, horizontal grid and tick labels at multiples of y_step.
void write_panel_axes(std::ostream& out, const XAxis& axis, const Panel& panel,
                      const std::vector<double>& frame_ticks, double y_step) {
  out << "<g class=\"grid\" stroke=\"" << kGridColour << "\" stroke-width=\"1\">\n";
  for (const double f : frame_ticks) {
    const double x = axis.x(f);
    out << "<line x1=\"" << num(x) << "\" y1=\"" << num(panel.top) << "\" x2=\"" << num(x)
        << "\" y2=\"" << num(panel.bottom()) << "\"/>\n";
  }
  const int decimals = step_decimals(y_step);
  const double first = std::ceil(panel.ymin / y_step - 1e-9) * y_step;
  std::vector<double> y_ticks;
  for (double v = first; v <= panel.ymax + y_step * 1e-9; v += y_step) y_ticks.push_back(v);
  for (const double v : y_ticks) {
    const double y = panel.y(v);
    out << "<line x1=\"" << num(axis.left) << "\" y1=\"" << num(y) << "\" x2=\"" << num(axis.right())
        << "\" y2=\"" << num(y) << "\"/>\n";
  }
  out << "</g>\n";
  out << "<g class=\"y-axis\" fill=\"" << kTextColour << "\">\n";
  for (const double v : y_ticks) {
    const double y = panel.y(v);
    out << "<line x1=\"" << num(axis.left - 4) << "\" y1=\"" << num(y) << "\" x2=\""
        << num(axis.left) << "\" y2=\"" << num(y) << "\" stroke=\"" << kTextColour << "\"/>\n";
    write_text(out, axis.left - 6, y + 3.5, fixed(v, decimals), "end", 10);
  }
  out << "</g>\n";
}

void write_panel_frame(std::ostream& out, const XAxis& axis, const Panel& panel,
                       const std::string& caption) {
  out << "<rect x=\"" << num(axis.left) << "\" y=\"" << num(panel.top) << "\" width=\""
      << num(axis.width) << "\" height=\"" << num(panel.height)
      << "\" fill=\"none\" stroke=\"#888888\" stroke-width=\"1\"/>\n";
  if (caption.empty()) return;
  // A rotated title left of the tick labels, shortened to the panel's height.
  std::string text = caption;
  const auto fits = static_cast<std::size_t>(std::max((panel.height - 8) / kCharWidth, 4.0));
  if (text.size() > fits) text = text.substr(0, fits - 3) + "...";
  const double x = axis.left - 40, y = panel.top + panel.height / 2;
  out << "<text x=\"0\" y=\"0\" transform=\"translate(" << num(x) << ' ' << num(y)
      << ") rotate(-90)\" font-size=\"11.0\" font-weight=\"bold\" text-anchor=\"middle\">"
      << escape(text) << "</text>\n";
}

/// y range of an extra curve: its finite values and threshold, padded by 5 %.
std::pair<double, double> extra_range(const PlotCurve& curve, int frames) {
  double low = INFINITY, high = -INFINITY;
  const Eigen::Index n = std::min<Eigen::Index>(curve.values.size(), frames);
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!std::isfinite(curve.values[i])) continue;
    low = std::min(low, curve.values[i]);
    high = std::max(high, curve.values[i]);
  }
  if (curve.threshold && std::isfinite(*curve.threshold)) {
    low = std::min(low, *curve.threshold);
    high = std::max(high, *curve.threshold);
  }
  if (!(low <= high)) return {0, 1};
  if (high - low < 1e-12) {
    const double pad = std::max(std::abs(low) * 0.1, 1.0);
    return {low - pad, high + pad};
  }
  const double pad = 0.05 * (high - low);
  return {low - pad, high + pad};
}

struct LegendItem {
  enum Kind { line, dashed, band, swatch, marker } kind;
  std::string colour;
  double opacity;
  std::string text;
};

/// Writes the legend in rows from (left, y), wrapping before `right`; returns the last row's y.
double write_legend(std::ostream& out, const std::vector<LegendItem>& items, double left,
                    double right, double y) {
  out << "<g class=\"legend\" fill=\"" << kTextColour << "\">\n";
  double x = left;
  for (const LegendItem& item : items) {
    const double item_width = 28 + text_width(item.text);
    if (x > left && x + item_width > right) {
      x = left;
      y += kLegendRow;
    }
    switch (item.kind) {
      case LegendItem::line:
      case LegendItem::dashed:
        out << "<line x1=\"" << num(x) << "\" y1=\"" << num(y - 4) << "\" x2=\"" << num(x + 22)
            << "\" y2=\"" << num(y - 4) << "\" stroke=\"" << item.colour << "\" stroke-width=\""
            << (item.kind == LegendItem::line ? "2.0" : "1.5") << "\""
            << (item.kind == LegendItem::dashed ? " stroke-dasharray=\"5 3\"" : "") << "/>\n";
        break;
      case LegendItem::band:
      case LegendItem::swatch:
        out << "<rect x=\"" << num(x) << "\" y=\"" << num(y - 10) << "\" width=\"22.0\" height=\"12.0\" fill=\""
            << item.colour << "\" fill-opacity=\"" << fixed(item.opacity, 2)
            << "\" stroke=\"#999999\" stroke-width=\"0.5\"/>\n";
        break;
      case LegendItem::marker:
        out << "<path d=\"M" << num(x + 7) << ',' << num(y - 10) << " L" << num(x + 15) << ','
            << num(y - 10) << " L" << num(x + 11) << ',' << num(y - 3) << " Z\" fill=\""
            << item.colour << "\"/>\n";
        break;
    }
    write_text(out, x + 28, y, item.text, "start", 11);
    x += item_width + 18;
  }
  out << "</g>\n";
  return y;
}

}  // namespace

void write_svg(std::ostream& out, const Segmentation& result, const PlotOptions& options) {
  const int frames = std::max(result.frames, 1);
  const double width = std::max(options.width, 400);
  XAxis axis{kLeft, width - kLeft - kRight, frames};

  // Legend first: its rows push the panels down.
  std::vector<LegendItem> legend{
      {LegendItem::line, kAngleColour, 1, "angle CCF"},
      {LegendItem::line, kDistanceColour, 1, "distance CCF"},
      {LegendItem::band, kConfidenceFill, kConfidenceOpacity * 2, "confidence region"},
      {LegendItem::band, kPendingFill, kPendingOpacity, "pending region"},
      {LegendItem::line, kBoundaryColour, 1, "boundary"},
      {LegendItem::dashed, kProvisionalColour, 1, "provisional frame"},
      {LegendItem::marker, "#555555", 1, "coarse candidate"}};
  for (const PlotCurve& curve : options.extra)
    legend.push_back({LegendItem::line, kExtraColour, 1, curve.name});
  if (std::any_of(options.extra.begin(), options.extra.end(),
                  [](const PlotCurve& c) { return c.threshold.has_value(); }))
    legend.push_back({LegendItem::dashed, kThresholdColour, 1, "threshold"});
  if (options.truth != nullptr)
    legend.push_back({LegendItem::swatch, kLabelColours[0], 1, "truth segment (label)"});
  std::ostringstream legend_svg;
  const double first_top =
      write_legend(legend_svg, legend, axis.left, axis.right(), kLegendTop) + kAxisAbove;

  // Panels, top to bottom.
  // [0, 180] with a little room so extrema do not run along the frame.
  Panel angle{first_top, kCcfHeight, -kCcfPad, 180 + kCcfPad};
  Panel distance{angle.bottom() + kGap, kCcfHeight, -kCcfPad, 180 + kCcfPad};
  std::vector<Panel> extras;
  double bottom = distance.bottom();
  for (const PlotCurve& curve : options.extra) {
    const auto [low, high] = extra_range(curve, frames);
    extras.push_back({bottom + kGap, kExtraHeight, low, high});
    bottom = extras.back().bottom();
  }
  const double data_bottom = bottom;
  Panel truth_strip{bottom + kGap, kTruthHeight, 0, 1};
  if (options.truth != nullptr) bottom = truth_strip.bottom();
  const double height = bottom + kBottom;

  const double frame_step = nice_step(frames, axis.width / 110);
  std::vector<double> frame_ticks;
  for (double f = 0; f <= frames + 1e-9; f += frame_step) frame_ticks.push_back(f);
  const double seconds = frames / options.fps;
  const double second_step = nice_step(seconds, axis.width / 90);

  out << "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"" << num(width)
      << "\" height=\"" << num(height) << "\" viewBox=\"0 0 " << num(width) << ' ' << num(height)
      << "\" font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\">\n";
  out << "<title>" << escape(options.title) << "</title>\n";
  out << "<defs>\n<clipPath id=\"data-panels\">\n";
  const auto clip_rect = [&](const Panel& p) {
    out << "<rect x=\"" << num(axis.left) << "\" y=\"" << num(p.top) << "\" width=\""
        << num(axis.width) << "\" height=\"" << num(p.height) << "\"/>\n";
  };
  clip_rect(angle);
  clip_rect(distance);
  for (const Panel& p : extras) clip_rect(p);
  out << "</clipPath>\n</defs>\n";
  out << "<rect x=\"0\" y=\"0\" width=\"" << num(width) << "\" height=\"" << num(height)
      << "\" fill=\"#ffffff\"/>\n";

  // Title, summary, legend.
  out << "<g class=\"header\" fill=\"" << kTextColour << "\">\n";
  write_text(out, axis.left, 22, options.title, "start", 16, " font-weight=\"bold\"");
  char summary[160];
  std::snprintf(summary, sizeof summary, "%d frames (%.1f s at %.0f fps), %zu boundaries, %zu pending regions",
                result.frames, result.frames / options.fps, options.fps, result.boundaries.size(),
                result.regions.pending.size());
  // The summary right-aligned on the title row, when a long title leaves room for it.
  if (text_width(options.title) * 16 / 11 * 1.1 + text_width(summary) + 24 <= axis.width)
    write_text(out, axis.right(), 22, summary, "end", 11);
  out << "</g>\n";
  out << legend_svg.str();

  // Seconds axis above the first panel.
  out << "<g class=\"seconds-axis\" fill=\"" << kTextColour << "\">\n";
  const int second_decimals = step_decimals(second_step);
  for (double s = 0; s <= seconds + 1e-9; s += second_step) {
    const double x = axis.x(s * options.fps);
    out << "<line x1=\"" << num(x) << "\" y1=\"" << num(angle.top - 4) << "\" x2=\"" << num(x)
        << "\" y2=\"" << num(angle.top) << "\" stroke=\"" << kTextColour << "\"/>\n";
    write_text(out, x, angle.top - 7, fixed(s, second_decimals), "middle", 10);
  }
  write_text(out, axis.left - 12, angle.top - 7, "s", "end", 10, " font-style=\"italic\"");
  out << "</g>\n";

  // Grids and y axes.
  write_panel_axes(out, axis, angle, frame_ticks, 45);
  write_panel_axes(out, axis, distance, frame_ticks, 45);
  for (const Panel& p : extras) write_panel_axes(out, axis, p, frame_ticks, nice_step(p.ymax - p.ymin, 4));

  // Regions, clipped to the data panels.
  out << "<g class=\"regions\" clip-path=\"url(#data-panels)\">\n";
  const double span_top = angle.top, span_height = data_bottom - angle.top;
  for (const Interval& c : result.regions.confidence) {
    if (c.empty()) continue;
    write_rect(out, "confidence", axis.x(c.start), span_top, axis.x(c.end + 1) - axis.x(c.start),
               span_height, kConfidenceFill, kConfidenceOpacity);
  }
  for (const PendingRegion& p : result.regions.pending) {
    // At least 3 px wide so a one-frame region stays visible.
    const double x0 = axis.x(p.frames.start), x1 = axis.x(p.frames.end + 1);
    const double w = std::max(x1 - x0, 3.0);
    write_rect(out, "pending", (x0 + x1 - w) / 2, span_top, w, span_height, kPendingFill,
               kPendingOpacity);
  }
  out << "</g>\n";

  // Curves.
  out << "<g class=\"curves\">\n";
  write_curve(out, result.angle_ccf.normalised, result.frames, axis, angle, kAngleColour, "ccf-angle");
  write_curve(out, result.distance_ccf.normalised, result.frames, axis, distance, kDistanceColour,
              "ccf-distance");
  for (std::size_t k = 0; k < extras.size(); ++k) {
    out << "<g class=\"extra-panel\">\n";
    write_curve(out, options.extra[k].values, result.frames, axis, extras[k], kExtraColour,
                "extra-curve");
    if (const auto& t = options.extra[k].threshold; t && std::isfinite(*t)) {
      const double y = extras[k].y(*t);
      out << "<line class=\"threshold\" x1=\"" << num(axis.left) << "\" y1=\"" << num(y)
          << "\" x2=\"" << num(axis.right()) << "\" y2=\"" << num(y) << "\" stroke=\""
          << kThresholdColour << "\" stroke-width=\"1.2\" stroke-dasharray=\"6 4\"/>\n";
    }
    out << "</g>\n";
  }
  out << "</g>\n";

  // Coarse candidates of each feature set: small ticks at the top of its own panel.
  const auto candidates = [&](const std::vector<Candidate>& list, const Panel& panel,
                              const char* colour) {
    for (const Candidate& c : list) {
      const double x = axis.x(c.frame);
      out << "<path d=\"M" << num(x - 4) << ',' << num(panel.top) << " L" << num(x + 4) << ','
          << num(panel.top) << " L" << num(x) << ',' << num(panel.top + 7) << " Z\" fill=\""
          << colour << "\"/>\n";
    }
  };
  out << "<g class=\"candidates\">\n";
  candidates(result.angle_candidates, angle, kAngleColour);
  candidates(result.distance_candidates, distance, kDistanceColour);
  out << "</g>\n";

  // Provisional frames and boundaries across every data panel.
  out << "<g class=\"marks\">\n";
  for (const PendingRegion& p : result.regions.pending)
    write_vline(out, axis.x(p.provisional), angle.top, data_bottom, kProvisionalColour, 1.2,
                "provisional", "5 3");
  for (const int b : result.boundaries)
    write_vline(out, axis.x(b), angle.top, data_bottom, kBoundaryColour, 1.6, "boundary");
  out << "</g>\n";

  // Panel frames and captions on top.
  out << "<g class=\"frames\" fill=\"" << kTextColour << "\">\n";
  write_panel_frame(out, axis, angle, "angle CCF");
  write_panel_frame(out, axis, distance, "distance CCF");
  for (std::size_t k = 0; k < extras.size(); ++k)
    write_panel_frame(out, axis, extras[k], options.extra[k].name);
  out << "</g>\n";

  // Truth strip.
  if (options.truth != nullptr) {
    const Truth& truth = *options.truth;
    out << "<g class=\"truth-strip\">\n";
    std::map<std::string, std::size_t> colours;
    for (std::size_t i = 0; i < truth.segments.size(); ++i) {
      const Interval& s = truth.segments[i];
      const std::string label = i < truth.labels.size() ? truth.labels[i] : std::string();
      const std::size_t colour =
          colours.emplace(label, colours.size()).first->second % std::size(kLabelColours);
      const double x0 = axis.x(std::clamp(s.start, 0, frames));
      const double x1 = axis.x(std::clamp(s.end + 1, 0, frames));
      write_rect(out, "truth-segment", x0, truth_strip.top, x1 - x0, truth_strip.height,
                 kLabelColours[colour], 1);
      if (!label.empty() && x1 - x0 >= text_width(label) + 6)
        write_text(out, (x0 + x1) / 2, truth_strip.top + truth_strip.height / 2 + 4, label,
                   "middle", 11, " fill=\"#222222\"");
    }
    for (const Interval& t : truth.transitions) {
      if (t.empty()) continue;
      write_rect(out, "truth-transition", axis.x(t.start), truth_strip.top,
                 axis.x(t.end + 1) - axis.x(t.start), truth_strip.height, "#000000", 0.15);
    }
    for (std::size_t i = 1; i < truth.segments.size(); ++i)
      write_vline(out, axis.x(truth.segments[i].start), truth_strip.top, truth_strip.bottom(),
                  "#333333", 1.2, "truth-boundary");
    write_panel_frame(out, axis, truth_strip, "");
    write_text(out, axis.left - 6, truth_strip.top + truth_strip.height / 2 + 4, "truth", "end",
               11, " font-weight=\"bold\" fill=\"#222222\"");
    out << "</g>\n";
  }

  // Frame axis below everything.
  out << "<g class=\"frame-axis\" fill=\"" << kTextColour << "\">\n";
  for (const double f : frame_ticks) {
    const double x = axis.x(f);
    out << "<line x1=\"" << num(x) << "\" y1=\"" << num(bottom) << "\" x2=\"" << num(x)
        << "\" y2=\"" << num(bottom + 4) << "\" stroke=\"" << kTextColour << "\"/>\n";
    write_text(out, x, bottom + 15, fixed(f, 0), "middle", 10);
  }
  char frame_label[40];
  std::snprintf(frame_label, sizeof frame_label, "frame (%.0f fps)", options.fps);
  write_text(out, axis.left + axis.width / 2, bottom + 34, frame_label, "middle", 11);
  out << "</g>\n";
  out << "</svg>\n";
}

void write_svg_file(const std::string& path, const Segmentation& result,
                    const PlotOptions& options) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw std::runtime_error(path + ": cannot open SVG file for writing");
  write_svg(out, result, options);
  out.close();
  if (!out) throw std::runtime_error(path + ": cannot write SVG file");
}

}  // namespace mocapseg
