// 3D Slicer's volume rendering presets, from their published control points
// (Slicer/Slicer, Modules/Loadable/VolumeRendering/Resources/presets.xml; 3D Slicer is BSD-style licensed):
// a scalar opacity function (value, opacity) and a colour function (value, r, g, b), each piecewise linear.
// They become one transfer function with a point at every value either names, which represents both
// exactly. Slicer's opacities are VTK's, per unit distance: 1 world unit, VTK's default.
#include "brume/scene/transfer.h"
#include "brume/core/error.h"

#include <algorithm>
#include <set>
#include <sstream>

namespace brume {
namespace {

struct Preset {
    const char* name;
    const char* opacity;  // v a v a ...
    const char* color;    // v r g b v r g b ...
};

const Preset kPresets[] = {
    {"CT-AAA", "-3024 0 143.556 0 166.222 0.686275 214.389 0.696078 419.736 0.833333 3071 0.803922",
     "-3024 0 0 0 143.556 0.615686 0.356863 0.184314 166.222 0.882353 0.603922 0.290196 214.389 1 1 1 419.736 1 0.937033 "
     "0.954531 3071 0.827451 0.658824 1"},
    {"CT-Bone", "-3024 0 -16.4458 0 641.385 0.715686 3071 0.705882",
     "-3024 0 0 0 -16.4458 0.729412 0.254902 0.301961 641.385 0.905882 0.815686 0.552941 3071 1 1 1"},
    {"CT-Soft-Tissue", "-2048 0 -167.01 0 -160 1 240 1 3661 1",
     "-2048 0 0 0 -167.01 0 0 0 -160 0.0556356 0.0556356 0.0556356 240 1 1 1 3661 1 1 1"},
    {"MR-Angio", "-2048 0 151.354 0 158.279 0.4375 190.112 0.580357 200.873 0.732143 3661 0.741071",
     "-2048 0 0 0 151.354 0 0 0 158.279 0.74902 0.376471 0 190.112 1 0.866667 0.733333 200.873 0.937255 0.937255 "
     "0.937255 3661 1 1 1"},
    {"MR-Default", "0 0 20 0 40 0.15 120 0.3 220 0.375 1024 0.5",
     "0 0 0 0 20 0.168627 0 0 40 0.403922 0.145098 0.0784314 120 0.780392 0.607843 0.380392 220 0.847059 0.835294 "
     "0.788235 1024 1 1 1"},
};

std::vector<double> numbers(const char* text)
{
    std::vector<double> v;
    std::istringstream in(text);
    for (double x; in >> x;) v.push_back(x);
    return v;
}

// Piecewise-linear interpolation of (x, y...) rows of `stride` numbers, column `col`, clamped at the ends.
double interpolate(const std::vector<double>& rows, size_t stride, size_t col, double x)
{
    const size_t n = rows.size() / stride;
    if (x <= rows[0]) return rows[col];
    for (size_t i = 0; i + 1 < n; ++i) {
        const double x0 = rows[i * stride], x1 = rows[(i + 1) * stride];
        if (x <= x1) {
            const double f = (x - x0) / (x1 - x0);
            return rows[i * stride + col] + (rows[(i + 1) * stride + col] - rows[i * stride + col]) * f;
        }
    }
    return rows[(n - 1) * stride + col];
}

struct Colormap {
    const char* name;
    float rgb[256 * 3];
};

const Colormap kColormaps[] = {
#include "colormaps.inc"
};

} // namespace

std::vector<std::string> transferColormapNames()
{
    std::vector<std::string> names{"gray"};
    for (const Colormap& c : kColormaps) names.push_back(c.name);
    return names;
}

bool transferColormap(const std::string& name, TransferFunction& out)
{
    out = TransferFunction{};
    out.relative = true;  // opacity as extinction: exact, and the cheapest
    if (name == "gray" || name == "grey") {
        out.points = {TransferPoint{0.0, glm::dvec3(0.0), 0.0}, TransferPoint{1.0, glm::dvec3(1.0), 0.5}};
        return true;
    }
    for (const Colormap& c : kColormaps) {
        if (name != c.name) continue;
        for (int i = 0; i < 256; ++i) {
            const double u = i / 255.0;
            out.points.push_back(TransferPoint{u, glm::dvec3(c.rgb[3 * i], c.rgb[3 * i + 1], c.rgb[3 * i + 2]), 0.5 * u});
        }
        return true;
    }
    return false;
}

std::vector<std::string> transferPresetNames()
{
    std::vector<std::string> names;
    for (const Preset& p : kPresets) names.push_back(p.name);
    return names;
}

bool transferPreset(const std::string& name, TransferFunction& out)
{
    for (const Preset& p : kPresets) {
        if (name != p.name) continue;
        const std::vector<double> a = numbers(p.opacity), c = numbers(p.color);
        std::set<double> values;
        for (size_t i = 0; i < a.size(); i += 2) values.insert(a[i]);
        for (size_t i = 0; i < c.size(); i += 4) values.insert(c[i]);
        out = TransferFunction{};
        out.unitDistance = 1.0;
        for (double v : values) {
            TransferPoint q;
            q.value = v;
            q.opacity = interpolate(a, 2, 1, v);
            q.color = {interpolate(c, 4, 1, v), interpolate(c, 4, 2, v), interpolate(c, 4, 3, v)};
            out.points.push_back(q);
        }
        // Slicer allows an opacity of 1, which per unit distance is infinite extinction: just below it.
        for (TransferPoint& q : out.points) q.opacity = std::min(q.opacity, 1.0 - 1e-6);
        return true;
    }
    return false;
}

} // namespace brume
