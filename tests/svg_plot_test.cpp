// The SVG figure writer on a hand-built segmentation: structure, element counts, truth strip,
// extra score panels, escaping, decimation and file errors.
#include "mocapseg/svg_plot.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>
#include <filesystem>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "mocapseg/evaluation.hpp"

namespace mocapseg {
namespace {

std::size_t count(const std::string& text, const std::string& needle) {
  std::size_t n = 0;
  for (std::size_t at = text.find(needle); at != std::string::npos;
       at = text.find(needle, at + needle.size()))
    ++n;
  return n;
}

std::string trimmed(std::string text) {
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back()))) text.pop_back();
  return text;
}

Segmentation synthetic(int frames = 600) {
  Segmentation s;
  s.frames = frames;
  s.angle_ccf.normalised.resize(frames);
  s.distance_ccf.normalised.resize(frames);
  for (int i = 0; i < frames; ++i) {
    s.angle_ccf.normalised[i] = 90 + 80 * std::sin(i * 0.05);
    s.distance_ccf.normalised[i] = i < frames / 2 ? 40 + 30 * std::cos(i * 0.1) : 140;
  }
  s.angle_candidates = {{300, {280, 320}}};
  s.distance_candidates = {{305, {290, 310}}};
  s.regions.confidence = {{0, 289}, {311, frames - 1}};
  s.regions.pending = {{{290, 310}, 300, true, true}};
  s.boundaries = {302};
  s.segments = segments_from_boundaries(s.boundaries, frames);
  return s;
}

PlotOptions titled(const std::string& title, int width = 1600) {
  PlotOptions options;
  options.title = title;
  options.width = width;
  return options;
}

std::string render(const Segmentation& s, const PlotOptions& options) {
  std::ostringstream out;
  write_svg(out, s, options);
  return out.str();
}

/// The number in the attribute `name="..."` of the first element at or after `from`.
double attribute(const std::string& svg, const std::string& name, std::size_t from) {
  const std::string key = " " + name + "=\"";
  return std::stod(svg.substr(svg.find(key, from) + key.size()));
}

/// The seconds axis's ticks, in order: each one's label (seconds) and the x of its tick mark.
std::vector<std::pair<double, double>> seconds_ticks(const std::string& svg) {
  const std::size_t start = svg.find("class=\"seconds-axis\"");
  const std::size_t end = svg.find("</g>", start);
  std::vector<std::pair<double, double>> ticks;
  for (std::size_t at = svg.find("<line", start); at < end; at = svg.find("<line", at + 1)) {
    const std::size_t label = svg.find('>', svg.find("<text", at)) + 1;
    ticks.emplace_back(std::stod(svg.substr(label)), attribute(svg, "x1", at));
  }
  return ticks;
}

void expect_well_formed(const std::string& svg) {
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  const std::string end = trimmed(svg);
  ASSERT_GE(end.size(), 6u);
  EXPECT_EQ(end.substr(end.size() - 6), "</svg>");
  EXPECT_EQ(count(svg, "<g"), count(svg, "</g>"));
  EXPECT_EQ(count(svg, "<svg"), 1u);
  EXPECT_EQ(count(svg, "<text"), count(svg, "</text>"));
  EXPECT_EQ(count(svg, "<"), count(svg, ">"));
  EXPECT_EQ(svg.find("nan"), std::string::npos);
  EXPECT_EQ(svg.find("inf"), std::string::npos);
}

TEST(SvgPlot, WellFormedWithOneElementPerRegionAndBoundary) {
  Segmentation s = synthetic();
  s.boundaries = {150, 302, 450};
  s.regions.pending.push_back({{440, 460}, 450, false, true});
  const std::string svg = render(s, titled("13_30"));
  expect_well_formed(svg);
  EXPECT_EQ(count(svg, "class=\"boundary\""), 3u);
  EXPECT_EQ(count(svg, "class=\"pending\""), 2u);
  EXPECT_EQ(count(svg, "class=\"provisional\""), 2u);
  EXPECT_EQ(count(svg, "class=\"confidence\""), 2u);
  EXPECT_EQ(count(svg, "class=\"ccf-angle\""), 1u);
  EXPECT_EQ(count(svg, "class=\"ccf-distance\""), 1u);
  EXPECT_EQ(count(svg, "class=\"truth-strip\""), 0u);
  EXPECT_EQ(count(svg, "class=\"extra-panel\""), 0u);
  EXPECT_NE(svg.find("class=\"legend\""), std::string::npos);
  EXPECT_NE(svg.find(">13_30<"), std::string::npos);
}

TEST(SvgPlot, DeterministicOutput) {
  const Segmentation s = synthetic();
  EXPECT_EQ(render(s, titled("x")), render(s, titled("x")));
}

TEST(SvgPlot, SecondsTicksSitAtTheirFramesAtTheTakesRate) {
  PlotOptions options = titled("t");
  options.fps = 60;
  const int frames = 600;  // 10 s at 60 fps
  const std::string svg = render(synthetic(frames), options);
  // The data panels' clip rectangle spans the frame axis.
  const std::size_t clip = svg.find("<clipPath");
  const double left = attribute(svg, "x", clip), width = attribute(svg, "width", clip);
  const auto ticks = seconds_ticks(svg);
  ASSERT_GE(ticks.size(), 2u);
  for (const auto& [seconds, x] : ticks)
    EXPECT_NEAR(x, left + width * seconds * options.fps / frames, 0.05) << seconds << " s";
  EXPECT_DOUBLE_EQ(ticks.back().first, 10.0);  // the last tick at the take's end
}

TEST(SvgPlot, TruthStripOnlyWithTruth) {
  const Segmentation s = synthetic();
  Truth truth;
  truth.frames = 600;
  truth.segments = {{0, 309}, {310, 599}};
  truth.labels = {"walk", "run"};
  PlotOptions options = titled("t");
  EXPECT_EQ(count(render(s, options), "truth"), 0u);
  options.truth = &truth;
  const std::string svg = render(s, options);
  expect_well_formed(svg);
  EXPECT_EQ(count(svg, "class=\"truth-strip\""), 1u);
  EXPECT_EQ(count(svg, "class=\"truth-segment\""), 2u);
  EXPECT_EQ(count(svg, "class=\"truth-boundary\""), 1u);
  EXPECT_NE(svg.find(">walk<"), std::string::npos);
  EXPECT_NE(svg.find(">run<"), std::string::npos);
  // Truth boundaries are not counted as detected boundaries.
  EXPECT_EQ(count(svg, "class=\"boundary\""), 1u);
}

TEST(SvgPlot, EscapesTitleAndNames) {
  const Segmentation s = synthetic();
  PlotOptions options = titled("a <b> & \"c\"");
  options.extra.push_back({"score <&>", Eigen::VectorXd::Zero(600), std::nullopt});
  const std::string svg = render(s, options);
  expect_well_formed(svg);
  EXPECT_NE(svg.find("a &lt;b&gt; &amp; &quot;c&quot;"), std::string::npos);
  EXPECT_NE(svg.find("score &lt;&amp;&gt;"), std::string::npos);
  EXPECT_EQ(svg.find("<b>"), std::string::npos);
  EXPECT_EQ(svg.find("<&>"), std::string::npos);
}

TEST(SvgPlot, ExtraPanelsWithThreshold) {
  const Segmentation s = synthetic();
  Eigen::VectorXd score = Eigen::VectorXd::LinSpaced(600, -2.0, 5.0);
  score[100] = std::nan("");  // breaks the line into two runs
  PlotOptions options = titled("t");
  options.extra.push_back({"score", score, 1.5});
  options.extra.push_back({"flat", Eigen::VectorXd::Constant(600, 3.0), std::nullopt});
  const std::string svg = render(s, options);
  expect_well_formed(svg);
  EXPECT_EQ(count(svg, "class=\"extra-panel\""), 2u);
  EXPECT_EQ(count(svg, "class=\"threshold\""), 1u);
  EXPECT_EQ(count(svg, "class=\"extra-curve\""), 3u);
  EXPECT_EQ(count(svg, "class=\"boundary\""), 1u);
}

TEST(SvgPlot, LongCurvesAreDecimatedKeepingExtrema) {
  const int frames = 100000;
  Segmentation s = synthetic(frames);
  s.angle_ccf.normalised.setConstant(90);
  s.angle_ccf.normalised[54321] = 180;  // a one-frame spike must survive
  s.angle_ccf.normalised[54322] = 0;
  const std::string svg = render(s, titled("long", 1600));
  expect_well_formed(svg);
  const std::size_t start = svg.find("class=\"ccf-angle\"");
  ASSERT_NE(start, std::string::npos);
  const std::size_t points = svg.find("points=\"", start) + 8;
  const std::string list = svg.substr(points, svg.find('"', points) - points);
  const std::size_t n = count(list, ",");
  EXPECT_LE(n, 2000u);
  EXPECT_GE(n, 1000u);
  // y of 180 and 0 on the angle panel (top 84, height 180 for [-6, 186]).
  EXPECT_NE(list.find(",89.6"), std::string::npos);
  EXPECT_NE(list.find(",258.4"), std::string::npos);
}

TEST(SvgPlot, UnwritablePathNamesThePath) {
  const std::string path = "/nonexistent-dir-mocapseg/sub/plot.svg";
  try {
    write_svg_file(path, synthetic(), titled("t"));
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos);
  }
}

TEST(SvgPlot, WritesFile) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("mocapseg_svg_plot_test_" + std::to_string(std::random_device{}()) + ".svg");
  write_svg_file(path.string(), synthetic(), titled("t"));
  EXPECT_GT(std::filesystem::file_size(path), 1000u);
  std::filesystem::remove(path);
}

TEST(SvgPlot, EmptySegmentationStillRenders) {
  const std::string svg = render(Segmentation{}, titled(""));
  expect_well_formed(svg);
  EXPECT_EQ(count(svg, "class=\"boundary\""), 0u);
}

}  // namespace
}  // namespace mocapseg
