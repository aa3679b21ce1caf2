#include "svg_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace brume {
namespace {

std::string esc(const std::string& s)
{
    std::string o;
    for (char c : s) {
        if (c == '<') o += "&lt;";
        else if (c == '>') o += "&gt;";
        else if (c == '&') o += "&amp;";
        else if (c == '"') o += "&quot;";
        else o += c;
    }
    return o;
}

std::string fmt(const char* f, double v)
{
    char b[64];
    std::snprintf(b, sizeof b, f, v);
    return b;
}

const char* kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf"};

} // namespace

std::string logLogSvg(const PlotSpec& spec, const std::vector<PlotSeries>& series)
{
    const double W = 840, H = 480, L = 80, R = 290, T = 40, B = 60;
    double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
    for (const auto& s : series)
        for (auto [x, y] : s.points) {
            if (x > 0) { x0 = std::min(x0, x); x1 = std::max(x1, x); }
            if (y > 0) { y0 = std::min(y0, y); y1 = std::max(y1, y); }
        }
    if (spec.markerX > 0) { x0 = std::min(x0, spec.markerX); x1 = std::max(x1, spec.markerX); }
    if (x0 > x1) { x0 = 0.1; x1 = 1; }
    if (y0 > y1) { y0 = 1e-6; y1 = 1; }
    // Whole decades around the data; non-positive errors (exact agreement) sit on the floor.
    double lx0 = std::floor(std::log10(x0)), lx1 = std::ceil(std::log10(x1)), ly0 = std::floor(std::log10(y0)) - 1,
           ly1 = std::ceil(std::log10(y1));
    if (lx1 <= lx0) lx1 = lx0 + 1;
    if (ly1 <= ly0) ly1 = ly0 + 1;
    auto px = [&](double x) { return L + (std::log10(x) - lx0) / (lx1 - lx0) * (W - L - R); };
    auto py = [&](double y) { return H - B - (std::log10(std::max(y, std::pow(10.0, ly0))) - ly0) / (ly1 - ly0) * (H - T - B); };
    std::string o = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" +
                    fmt("%g", W) + "\" height=\"" + fmt("%g", H) + "\" viewBox=\"0 0 " + fmt("%g", W) + " " + fmt("%g", H) +
                    "\" font-family=\"sans-serif\" font-size=\"12\">\n";
    o += "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
    o += "<text x=\"" + fmt("%g", L) + "\" y=\"24\" font-size=\"15\">" + esc(spec.title) + "</text>\n";
    for (double d = lx0; d <= lx1; ++d) {
        double x = px(std::pow(10.0, d));
        o += "<line x1=\"" + fmt("%.1f", x) + "\" y1=\"" + fmt("%g", T) + "\" x2=\"" + fmt("%.1f", x) + "\" y2=\"" + fmt("%g", H - B) +
             "\" stroke=\"#ddd\"/>\n<text x=\"" + fmt("%.1f", x) + "\" y=\"" + fmt("%g", H - B + 16) +
             "\" text-anchor=\"middle\">1e" + fmt("%g", d) + "</text>\n";
    }
    for (double d = ly0; d <= ly1; ++d) {
        double y = py(std::pow(10.0, d));
        o += "<line x1=\"" + fmt("%g", L) + "\" y1=\"" + fmt("%.1f", y) + "\" x2=\"" + fmt("%g", W - R) + "\" y2=\"" + fmt("%.1f", y) +
             "\" stroke=\"#ddd\"/>\n<text x=\"" + fmt("%g", L - 6) + "\" y=\"" + fmt("%.1f", y + 4) +
             "\" text-anchor=\"end\">" + (d == ly0 ? "&#8804;1e" : "1e") + fmt("%g", d) + "</text>\n";
    }
    o += "<rect x=\"" + fmt("%g", L) + "\" y=\"" + fmt("%g", T) + "\" width=\"" + fmt("%g", W - L - R) + "\" height=\"" +
         fmt("%g", H - T - B) + "\" fill=\"none\" stroke=\"black\"/>\n";
    o += "<text x=\"" + fmt("%g", (L + W - R) / 2) + "\" y=\"" + fmt("%g", H - 16) + "\" text-anchor=\"middle\">" + esc(spec.xLabel) +
         " (log)</text>\n";
    o += "<text transform=\"translate(20," + fmt("%g", (T + H - B) / 2) + ") rotate(-90)\" text-anchor=\"middle\">" +
         esc(spec.yLabel) + " (log)</text>\n";
    if (spec.markerX > 0) {
        double x = px(spec.markerX);
        o += "<line x1=\"" + fmt("%.1f", x) + "\" y1=\"" + fmt("%g", T) + "\" x2=\"" + fmt("%.1f", x) + "\" y2=\"" + fmt("%g", H - B) +
             "\" stroke=\"black\" stroke-dasharray=\"5,4\"/>\n<text x=\"" + fmt("%.1f", x - 4) + "\" y=\"" + fmt("%g", T + 14) +
             "\" text-anchor=\"end\">" + esc(spec.markerLabel) + "</text>\n";
    }
    for (size_t i = 0; i < series.size(); ++i) {
        const std::string c = kColours[i % 8];
        std::string pts;
        for (auto [x, y] : series[i].points)
            if (x > 0) pts += fmt("%.1f", px(x)) + "," + fmt("%.1f", py(y)) + " ";
        o += "<polyline fill=\"none\" stroke=\"" + c + "\" stroke-width=\"1.8\" points=\"" + pts + "\"/>\n";
        for (auto [x, y] : series[i].points)
            if (x > 0)
                o += "<circle cx=\"" + fmt("%.1f", px(x)) + "\" cy=\"" + fmt("%.1f", py(y)) + "\" r=\"3.5\" fill=\"" + c + "\"/>\n";
        double ly = T + 10 + 20 * double(i);
        o += "<line x1=\"" + fmt("%g", W - R + 14) + "\" y1=\"" + fmt("%g", ly) + "\" x2=\"" + fmt("%g", W - R + 38) + "\" y2=\"" +
             fmt("%g", ly) + "\" stroke=\"" + c + "\" stroke-width=\"2\"/>\n<text x=\"" + fmt("%g", W - R + 44) + "\" y=\"" +
             fmt("%g", ly + 4) + "\">" + esc(series[i].name) + "</text>\n";
    }
    o += "</svg>\n";
    return o;
}

} // namespace brume
