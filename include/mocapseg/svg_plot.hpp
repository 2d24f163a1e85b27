// An SVG figure of one segmentation, in the style of the paper's figures 2-4: the angle and the
// distance CCF in two stacked panels over a frame axis, confidence regions (light bands), pending
// regions (orange bands), final boundaries (solid lines), provisional frames (dashed lines),
// optional extra score panels and an optional strip of human labels.
#pragma once

#include <Eigen/Dense>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "mocapseg/segmenter.hpp"

namespace mocapseg {

struct Truth;

/// One extra curve, drawn in its own panel below the CCFs with its own y range (e.g. a
/// detector's score and its threshold). values[i] belongs to frame i; entries past the take's
/// frame count are ignored and non-finite entries break the line.
struct PlotCurve {
  std::string name;
  Eigen::VectorXd values;
  std::optional<double> threshold;  ///< drawn as a dashed horizontal line
};

struct PlotOptions {
  std::string title;
  int width = 1600;               ///< pixels; clamped to at least 400
  const Truth* truth = nullptr;   ///< when given, a strip of labelled truth segments
  std::vector<PlotCurve> extra;   ///< one panel each, below the distance CCF
  double fps = kCmuFps;           ///< the take's rate: the seconds axis and the summary
};

/// Writes a self-contained SVG 1.1 document (no XML declaration: the text starts with "<svg").
/// Deterministic: fixed-point coordinates with one decimal. Each curve is decimated to at most
/// about 2000 points by keeping the minimum and maximum of each pixel bucket, so extrema survive.
/// Elements carry class attributes for tools and tests: "confidence" and "pending" (one rect per
/// region), "boundary" and "provisional" (one line per frame), "truth-strip" (a group, only with
/// a truth), "truth-segment", "extra-panel" (a group per PlotCurve), "threshold".
void write_svg(std::ostream& out, const Segmentation& result, const PlotOptions& options);

/// write_svg to a file. Throws std::runtime_error naming `path` when it cannot be written.
void write_svg_file(const std::string& path, const Segmentation& result,
                    const PlotOptions& options);

}  // namespace mocapseg
