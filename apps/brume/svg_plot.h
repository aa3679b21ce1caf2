// A log-log line plot as a standalone SVG file: one polyline with markers per series, decades on both
// axes, a legend, and an optional vertical marker (the reference's own cost on a frontier plot).
#pragma once
#include <string>
#include <utility>
#include <vector>

namespace brume {

struct PlotSeries {
    std::string name;
    std::vector<std::pair<double, double>> points;  // (x, y); values <= 0 are drawn at the axis floor
};

struct PlotSpec {
    std::string title, xLabel, yLabel;
    double markerX = 0;  // > 0: a dashed vertical line here
    std::string markerLabel;
};

std::string logLogSvg(const PlotSpec& spec, const std::vector<PlotSeries>& series);

} // namespace brume
