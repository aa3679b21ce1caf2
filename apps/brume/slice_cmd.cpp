// brume slice: the field resampled on a plane (multi-planar reformatting), as PNG through a window and a
// colormap, or as the raw values in a one-channel EXR.
#include "brume/convert/convert.h"
#include "brume/core/error.h"
#include "brume/core/parse.h"
#include "brume/io/image.h"
#include "brume/render/reslice.h"
#include "brume/scene/camera.h"
#include "brume/scene/transfer.h"
#include "brume/volume/volume.h"
#include "commands.h"
#include "input_options.h"
#include "cli.h"

#include <algorithm>
#include <optional>
#include <cmath>
#include <cstdio>

namespace brume {
namespace {

const char* kSliceAbout =
    "The field of FILE (any input of brume render) resampled on a plane with the renderer's reconstruction:\n"
    "an axis-aligned plane (--axis, --at), an oblique one (--plane), or three orthogonal ones side by side\n"
    "(--ortho3: axial, coronal, sagittal). PNG: the values through a window (--window, --level) and a\n"
    "colormap; EXR: the raw values in one float channel 'Y'.\n";

glm::dvec3 vec3(const std::string& text, const char* what, size_t n = 3)
{
    const auto v = parseList(text, what);
    if (v.size() != n) throw UsageError(std::string(what) + ": expected " + std::to_string(n) + " numbers, got '" + text + "'");
    return {v[0], v[1], v[2]};
}

// Display value in [0, 1] as the linear value the PNG writer's sRGB encoding turns back into it.
float displayToLinear(double d)
{
    d = std::clamp(d, 0.0, 1.0);
    return float(d <= 0.04045 ? d / 12.92 : std::pow((d + 0.055) / 1.055, 2.4));
}

// Whether the view's plane passes through the data's voxels (their index box, voxel extents, in world).
bool planeMeetsData(const Volume& vol, const SliceView& s)
{
    if (!vol.tree.hasDensity()) return true;  // an empty volume: its own message elsewhere
    const glm::dvec3 n = glm::cross(s.u, s.v);
    const glm::dvec3 a(vol.tree.densityMin.x - 0.5, vol.tree.densityMin.y - 0.5, vol.tree.densityMin.z - 0.5);
    const glm::dvec3 b(vol.tree.densityMax.x + 0.5, vol.tree.densityMax.y + 0.5, vol.tree.densityMax.z + 0.5);
    bool below = false, above = false;
    for (int c = 0; c < 8; ++c) {
        const glm::dvec3 p((c & 1) ? b.x : a.x, (c & 2) ? b.y : a.y, (c & 4) ? b.z : a.z);
        const double d = glm::dot(glm::dvec3(vol.worldFromIndex * glm::dvec4(p, 1.0)) - s.centre, n);
        below = below || d <= 0.0;
        above = above || d >= 0.0;
    }
    return below && above;
}

std::string boxText(const glm::dvec3& lo, const glm::dvec3& hi)
{
    char b[200];
    std::snprintf(b, sizeof b, "[%g, %g, %g] .. [%g, %g, %g]", lo.x, lo.y, lo.z, hi.x, hi.y, hi.z);
    return b;
}

} // namespace

int sliceCommand(const std::vector<std::string>& args)
{
    std::string file, output, grid, axis, plane, up, point, res, filter = "trilinear", colormap = "gray", tfSpec;
    double at = std::nan(""), pixel = 0.0, window = std::nan(""), level = std::nan("");
    bool ortho3 = false, quiet = false;
    InputOptions how;
    CLI::App app(kSliceAbout, "brume slice");
    setUpCommand(app);
    app.add_option("FILE", file, "a volume file")->required()->type_name("");
    app.add_option("-o,--output", output, "OUT.png (windowed, coloured) or OUT.exr (raw values)")->required()->type_name("OUT");
    app.add_option("--grid", grid, "the grid to read, by name or #I as brume info numbers them (default: the first float grid)")->type_name("NAME|#I");
    app.add_option("--axis", axis, "x, y or z: the plane perpendicular to it, as 3D Slicer's radiological views of a world in RAS "
                                   "(x, sagittal: right -y, up +z; y, coronal: right -x, up +z; z, axial: right -x, up +y; default z, "
                                   "or the axis a thin volume is thinnest along)")->type_name("x|y|z");
    app.add_option("--at", at, "the plane's world coordinate along --axis (default: the volume's centre)")->type_name("W");
    app.add_option("--plane", plane, "an oblique plane through P with normal N")->type_name("PX,PY,PZ,NX,NY,NZ");
    app.add_option("--up", up, "--plane: the image's up, made orthogonal to N (default +z, or +y for a normal along z)")
        ->type_name("X,Y,Z");
    app.add_flag("--ortho3", ortho3, "three orthogonal planes through --point side by side: axial (z), coronal (y), sagittal (x)");
    app.add_option("--point", point, "--ortho3: the point the planes pass through (default: the volume's centre)")->type_name("X,Y,Z");
    app.add_option("--pixel-size", pixel, "pixel size in world units (default: the smallest voxel side)")->type_name("S");
    app.add_option("--res", res, "image size instead of --pixel-size: the plane's view of the volume fitted into it")->type_name("WxH");
    app.add_option("--filter", filter, "reconstruction, as render's (default trilinear)")->type_name("nearest|trilinear");
    app.add_option("--window", window, "PNG: the width of the value range shown from black to white (default: the data's "
                                       "range)")->type_name("W");
    app.add_option("--level", level, "PNG: the value at the window's centre (default: the data range's middle)")->type_name("L");
    app.add_option("--colormap", colormap, "PNG: gray, viridis, magma, inferno, plasma or cividis across the window "
                                           "(default gray)")->type_name("NAME");
    app.add_option("--tf", tfSpec, "PNG: a transfer function (as render's --tf) instead of the window and colormap: each "
                                   "pixel its colour C(v) at its opacity a(v) (clamped to 1) over black")->type_name("SPEC");
    app.add_flag("-q,--quiet", quiet, "no summary line");
    addInputOptions(app, how);
    if (!parseCommand(app, "slice", args)) return 0;

    const int modes = int(!axis.empty() || !std::isnan(at)) + int(!plane.empty()) + int(ortho3);
    if (modes > 1) throw UsageError("slice: give one of --axis (with --at), --plane or --ortho3");
    if (!axis.empty() && axis != "x" && axis != "y" && axis != "z") throw UsageError("slice: --axis: expected x, y or z, got '" + axis + "'");
    if (filter != "nearest" && filter != "trilinear") throw UsageError("slice: --filter: expected nearest or trilinear, got '" + filter + "'");
    if (!(pixel >= 0.0) || !std::isfinite(pixel)) throw UsageError("slice: --pixel-size must be positive");
    if (!std::isnan(window) && (!(window > 0.0) || !std::isfinite(window))) throw UsageError("slice: --window must be positive");
    int rw = 0, rh = 0;
    if (!res.empty()) {
        if (pixel > 0.0) throw UsageError("slice: give --pixel-size or --res, not both");
        if (std::sscanf(res.c_str(), "%dx%d", &rw, &rh) != 2 || rw < 1 || rh < 1 || rw > 32768 || rh > 32768)
            throw UsageError("slice: --res: expected WxH (1 to 32768 each), got '" + res + "'");
    }
    TransferFunction cmap;
    if (!transferColormap(colormap, cmap)) {
        std::string names;
        for (const std::string& n : transferColormapNames()) names += (names.empty() ? "" : ", ") + n;
        throw UsageError("slice: --colormap: unknown colormap '" + colormap + "' (" + names + ")");
    }
    std::optional<TransferFunction> tf;
    if (!tfSpec.empty()) {
        try {
            const bool file = tfSpec.size() > 5 && tfSpec.compare(tfSpec.size() - 5, 5, ".json") == 0;
            tf = file ? readTransferFunctionFile(tfSpec) : parseTransferFunction(tfSpec, "slice: --tf");
        } catch (const ValueError& e) {
            throw UsageError(e.what());
        }
    }
    const std::string ext = output.size() > 4 ? output.substr(output.size() - 4) : "";
    if (ext != ".png" && ext != ".exr") throw UsageError("slice: the output must be .png or .exr, got '" + output + "'");
    // Options that would change nothing are refused, naming them.
    const bool shaped = !std::isnan(window) || !std::isnan(level) || app.count("--colormap") > 0;
    if (ext == ".exr" && (shaped || !tfSpec.empty()))
        throw UsageError(std::string("slice: ") + (tfSpec.empty() ? "--window, --level and --colormap shape" : "--tf shapes") +
                         " a PNG's colours; an EXR holds the raw values (write OUT.png)");
    if (!tfSpec.empty() && shaped) throw UsageError("slice: --tf colours the values itself: it takes no --window, --level or --colormap");
    if (!point.empty() && !ortho3) throw UsageError("slice: --point is the point --ortho3's planes pass through (give --ortho3, or --plane)");
    if (!up.empty() && plane.empty()) throw UsageError("slice: --up orients an oblique --plane");
    checkWritable(output);

    how.keepNegative = true;  // a slice shows true values (a scan's part below 0 is stored shifted)
    const Volume vol = readVolume(file, grid, how);
    if (!quiet) {
        for (const std::string& n : vol.notes) std::fprintf(stderr, "brume: %s\n", n.c_str());
        const SanitizeReport& bad = vol.sanitized;
        if (bad.total())
            std::fprintf(stderr, "brume: warning: %zu voxels of %s '%s' are shown as 0 (%zu NaN, %zu infinite, %zu below 0 where the "
                         "grid's empty value, its background, is 0)\n", bad.total(), vol.file.c_str(), vol.gridName.c_str(), bad.nan,
                         bad.infinite, bad.negative);
    }
    const Filter f = filter == "nearest" ? Filter::Nearest : Filter::Trilinear;
    glm::dvec3 lo, hi;
    vol.densityBoundsWorld(false, lo, hi);
    const glm::dvec3 centre = 0.5 * (lo + hi);
    std::vector<SliceView> views;
    try {
        if (ortho3) {
            const glm::dvec3 p = point.empty() ? centre : vec3(point, "--point");
            for (int a : {2, 1, 0}) views.push_back(axisView(vol, a, p[a], pixel, 0, 0));
        } else if (!plane.empty()) {
            const auto v = parseList(plane, "--plane");
            if (v.size() != 6) throw UsageError("slice: --plane: expected PX,PY,PZ,NX,NY,NZ, got '" + plane + "'");
            const glm::dvec3 p(v[0], v[1], v[2]), n(v[3], v[4], v[5]);
            glm::dvec3 u = up.empty() ? glm::dvec3(0, 0, 1) : vec3(up, "--up");
            if (up.empty() && glm::length(glm::cross(glm::normalize(n), u)) < 1e-6) u = glm::dvec3(0, 1, 0);
            views.push_back(planeView(vol, p, n, u, pixel, rw, rh));
        } else {
            const int a = axis.empty() ? viewAxis(lo, hi) : axis[0] - 'x';  // a thin volume face on
            views.push_back(axisView(vol, a, std::isnan(at) ? centre[a] : at, pixel, rw, rh));
        }
    } catch (const ValueError& e) {
        throw UsageError(e.what());
    }
    // A plane that misses the data shows nothing but the outside: refused, naming the data's box.
    for (const SliceView& s : views)
        if (!planeMeetsData(vol, s))
            throw ValueError(ortho3 ? "slice: --point " + point + " lies outside the data: a plane through it misses the volume, whose world box is " + boxText(lo, hi)
                                    : "slice: the plane misses the volume (its world box is " + boxText(lo, hi) + "): nothing to show");
    // One image: the views side by side, top-aligned.
    int width = 0, height = 0;
    for (const SliceView& s : views) {
        width += s.width;
        height = std::max(height, s.height);
    }
    std::vector<float> values(size_t(width) * size_t(height), 0.f);
    int x0 = 0;
    for (const SliceView& s : views) {
        const std::vector<float> one = resample(vol, f, s);
        for (int j = 0; j < s.height; ++j)
            std::copy(one.begin() + size_t(j) * size_t(s.width), one.begin() + size_t(j + 1) * size_t(s.width),
                      values.begin() + size_t(j) * size_t(width) + size_t(x0));
        x0 += s.width;
    }
    for (float& v : values) v = float(v + vol.valueOffset);  // true values (outside the data: its minimum, or 0)
    const Range r = vol.tree.valueRange();
    const double vlo = std::min(0.0, double(r.lo)) + vol.valueOffset, vhi = double(r.hi) + vol.valueOffset;
    const double w = !std::isnan(window) ? window : std::max(1e-30, vhi - vlo);
    const double l = std::isnan(level) ? vlo + 0.5 * w : level;
    if (ext == ".exr") {
        writeValueExr(output, width, height, values, "Y");
    } else {
        Image img(width, height);
        // A colormap's relative values placed across the data, as render places it.
        const std::optional<TransferFunction> placed =
            tf ? std::optional<TransferFunction>(tf->relative ? (tf->rangeGiven ? tf->mapped(tf->rangeLo, tf->rangeHi) : tf->mapped(vlo, vhi)) : *tf)
               : std::nullopt;
        for (size_t i = 0; i < values.size(); ++i) {
            const double u = std::clamp((values[i] - (l - 0.5 * w)) / w, 0.0, 1.0);
            const glm::dvec3 c = placed ? placed->color(values[i]) * std::clamp(placed->opacity(values[i]), 0.0, 1.0) : cmap.color(u);
            for (int k = 0; k < 3; ++k) img.rgba[4 * i + size_t(k)] = displayToLinear(c[k]);
            img.rgba[4 * i + 3] = 1.f;
        }
        writeImage(output, img);
    }
    if (!quiet) {
        const SliceView& s = views.front();
        std::printf("brume: wrote %s: %dx%d, pixel %g, %s, %s filter%s\n", output.c_str(), width, height, s.pixel,
                    ortho3 ? "three orthogonal planes" : !plane.empty() ? "oblique plane" : ("axis " + (axis.empty() ? std::string(1, char('x' + viewAxis(lo, hi))) : axis)).c_str(),
                    filter.c_str(), ext == ".exr" ? ", raw values in channel Y" : tf ? ", through the transfer function" : (", window " + std::to_string(w) + " level " + std::to_string(l)).c_str());
    }
    return 0;
}

} // namespace brume
