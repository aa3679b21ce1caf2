#include "brume/scene/transfer.h"
#include "brume/core/error.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace brume {
namespace {

// Index of the segment [points[i], points[i + 1]] holding v, and where in it (0..1); clamped at the ends.
size_t locate(const std::vector<TransferPoint>& p, double v, double& f)
{
    if (p.size() == 1 || v <= p.front().value) {
        f = 0.0;
        return 0;
    }
    if (v >= p.back().value) {
        f = 1.0;
        return p.size() - 2;
    }
    // Lookups come in runs along a ray, mostly in one segment: try the last one first.
    thread_local const TransferPoint* lastBase = nullptr;
    thread_local size_t last = 0;
    size_t i = last;
    if (lastBase != p.data() || i + 1 >= p.size() || !(v >= p[i].value && v < p[i + 1].value)) {
        auto it = std::upper_bound(p.begin(), p.end(), v, [](double x, const TransferPoint& q) { return x < q.value; });
        i = size_t(it - p.begin()) - 1;
        lastBase = p.data();
        last = i;
    }
    f = (v - p[i].value) / (p[i + 1].value - p[i].value);
    return i;
}

double parseNum(const std::string& s, const std::string& what)
{
    size_t used = 0;
    double d = 0;
    try {
        d = std::stod(s, &used);
    } catch (const std::exception&) {
        used = 0;
    }
    while (used < s.size() && std::isspace((unsigned char)s[used])) ++used;
    if (s.empty() || used != s.size()) throw ValueError(what + ": '" + s + "' is not a number");
    return d;
}

} // namespace

glm::dvec3 TransferFunction::color(double v) const
{
    double f;
    size_t i = locate(points, v, f);
    if (points.size() == 1) return points[0].color;
    return points[i].color + (points[i + 1].color - points[i].color) * f;
}

double TransferFunction::opacity(double v) const
{
    double f;
    size_t i = locate(points, v, f);
    if (points.size() == 1) return points[0].opacity;
    return points[i].opacity + (points[i + 1].opacity - points[i].opacity) * f;
}

double TransferFunction::extinction(double v) const
{
    const double a = opacity(v);
    return unitDistance > 0.0 ? -std::log1p(-a) / unitDistance : a;
}

double TransferFunction::maxExtinction(double lo, double hi) const
{
    // kappa is monotone in the interpolated opacity, which is linear between points: its maximum over
    // [lo, hi] is at an end or at a control value inside.
    double m = std::max(extinction(lo), extinction(hi));
    for (const TransferPoint& p : points)
        if (p.value > lo && p.value < hi) m = std::max(m, extinction(p.value));
    return m;
}

TransferFunction TransferFunction::mapped(double lo, double hi) const
{
    TransferFunction out = *this;
    out.relative = false;
    for (TransferPoint& p : out.points) p.value = lo + p.value * (hi - lo);
    return out;
}

std::vector<double> TransferFunction::knots() const
{
    // Where the opacity's slope changes (the ends included: it is constant beyond them). A colour kink
    // alone does not cut the ray: it changes no optical depth, and the emission's quadrature takes it.
    std::vector<double> k;
    for (size_t i = 0; i < points.size(); ++i) {
        if (i == 0 || i + 1 == points.size()) {
            k.push_back(points[i].value);
            continue;
        }
        // A kink where the point leaves the chord of its neighbours by more than rounding: a function whose
        // values were shifted (a scan's offset, a colormap's range) then has the knots it had unshifted.
        const TransferPoint &a = points[i - 1], &p = points[i], &b = points[i + 1];
        const double chord = a.opacity + (b.opacity - a.opacity) * ((p.value - a.value) / (b.value - a.value));
        if (std::abs(p.opacity - chord) > 1e-9 * std::max({std::abs(a.opacity), std::abs(p.opacity), std::abs(b.opacity)}))
            k.push_back(p.value);
    }
    return k;
}

std::string TransferFunction::describe() const
{
    std::string s;
    char buf[160];
    for (const TransferPoint& p : points) {
        std::snprintf(buf, sizeof buf, "%s%g:%g,%g,%g,%g", s.empty() ? "" : ";", p.value, p.color.x, p.color.y, p.color.z, p.opacity);
        s += buf;
    }
    return s;
}

void validateTransferFunction(const TransferFunction& tf, const std::string& what)
{
    if (tf.points.empty()) throw ValueError(what + ": a transfer function needs at least one point");
    if (!(tf.unitDistance >= 0.0) || !std::isfinite(tf.unitDistance))
        throw ValueError(what + ": the unit distance must be a positive number (or 0: opacity as extinction)");
    for (size_t i = 0; i < tf.points.size(); ++i) {
        const TransferPoint& p = tf.points[i];
        const std::string at = what + ": point " + std::to_string(i + 1);
        if (!std::isfinite(p.value)) throw ValueError(at + ": the value is not a finite number");
        for (int c = 0; c < 3; ++c)
            if (!std::isfinite(p.color[c]) || p.color[c] < 0.0) throw ValueError(at + ": colours must be finite and >= 0");
        if (!std::isfinite(p.opacity) || p.opacity < 0.0) throw ValueError(at + ": opacity must be finite and >= 0");
        if (tf.unitDistance > 0.0 && p.opacity >= 1.0)
            throw ValueError(at + ": with a unit distance, opacity must be below 1 (1 would be infinite extinction)");
        if (i > 0 && !(p.value > tf.points[i - 1].value))
            throw ValueError(at + ": values must increase strictly (" + std::to_string(tf.points[i - 1].value) + " then " +
                             std::to_string(p.value) + ")");
    }
}

TransferFunction parseTransferFunction(const std::string& text, const std::string& what)
{
    TransferFunction tf;
    if (!text.empty() && text.find(':') == std::string::npos && text.find_first_of("0123456789.-+") != 0) {
        if (transferPreset(text, tf) || transferColormap(text, tf)) return tf;
        std::string names, maps;
        for (const std::string& n : transferPresetNames()) names += (names.empty() ? "" : ", ") + n;
        for (const std::string& n : transferColormapNames()) maps += (maps.empty() ? "" : ", ") + n;
        throw ValueError(what + ": unknown preset or colormap '" + text + "' (presets: " + names + "; colormaps: " + maps + ")");
    }
    std::stringstream ss(text);
    std::string item;
    while (std::getline(ss, item, ';')) {
        if (item.find_first_not_of(" \t") == std::string::npos) continue;
        const size_t colon = item.find(':');
        if (colon == std::string::npos) throw ValueError(what + ": expected v:r,g,b,a (or v:a), got '" + item + "'");
        TransferPoint p;
        p.value = parseNum(item.substr(0, colon), what);
        std::vector<double> n;
        std::stringstream rest(item.substr(colon + 1));
        for (std::string part; std::getline(rest, part, ',');) n.push_back(parseNum(part, what));
        if (n.size() == 1) p.opacity = n[0];
        else if (n.size() == 4) {
            p.color = {n[0], n[1], n[2]};
            p.opacity = n[3];
        } else
            throw ValueError(what + ": expected v:r,g,b,a (or v:a), got '" + item + "'");
        tf.points.push_back(p);
    }
    validateTransferFunction(tf, what);
    return tf;
}

TransferFunction readTransferFunctionFile(const std::string& path)
{
    std::ifstream in(path);
    if (!in) throw IoError(path + ": cannot read the transfer function");
    nlohmann::json j;
    try {
        in >> j;
    } catch (const std::exception&) {
        throw IoError(path + ": not valid JSON");
    }
    auto fail = [&](const std::string& key, const std::string& msg) { throw IoError(path + ": " + key + ": " + msg); };
    if (!j.is_object()) fail("(top level)", "expected an object");
    TransferFunction tf;
    for (auto it = j.begin(); it != j.end(); ++it)
        if (it.key() != "points" && it.key() != "unit_distance") fail(it.key(), "unknown key");
    if (j.contains("unit_distance")) {
        if (!j["unit_distance"].is_number()) fail("unit_distance", "expected a number");
        tf.unitDistance = j["unit_distance"].get<double>();
    }
    if (!j.contains("points") || !j["points"].is_array()) fail("points", "expected an array of [v, r, g, b, a]");
    for (size_t i = 0; i < j["points"].size(); ++i) {
        const auto& p = j["points"][i];
        const std::string key = "points[" + std::to_string(i) + "]";
        if (!p.is_array() || (p.size() != 5 && p.size() != 2)) fail(key, "expected [v, r, g, b, a] or [v, a]");
        for (const auto& x : p)
            if (!x.is_number()) fail(key, "expected numbers");
        TransferPoint q;
        q.value = p[0].get<double>();
        if (p.size() == 2) q.opacity = p[1].get<double>();
        else {
            q.color = {p[1].get<double>(), p[2].get<double>(), p[3].get<double>()};
            q.opacity = p[4].get<double>();
        }
        tf.points.push_back(q);
    }
    try {
        validateTransferFunction(tf, path);
    } catch (const ValueError& e) {
        throw IoError(e.what());
    }
    return tf;
}

double GradientOpacity::at(double g) const
{
    if (g <= points.front().first) return points.front().second;
    if (g >= points.back().first) return points.back().second;
    const auto hi = std::upper_bound(points.begin(), points.end(), g, [](double x, const auto& p) { return x < p.first; });
    const auto lo = hi - 1;
    return lo->second + (hi->second - lo->second) * (g - lo->first) / (hi->first - lo->first);
}

GradientOpacity parseGradientOpacity(const std::string& text, const std::string& what)
{
    GradientOpacity go;
    std::stringstream ss(text);
    std::string item;
    while (std::getline(ss, item, ';')) {
        if (item.find_first_not_of(" \t") == std::string::npos) continue;
        const size_t colon = item.find(':');
        if (colon == std::string::npos) throw ValueError(what + ": expected g:a (a gradient magnitude and a factor), got '" + item + "'");
        const double g = parseNum(item.substr(0, colon), what), a = parseNum(item.substr(colon + 1), what);
        if (!(g >= 0.0) || !std::isfinite(g)) throw ValueError(what + ": gradient magnitudes must be 0 or more, got '" + item + "'");
        if (!(a >= 0.0 && a <= 1.0)) throw ValueError(what + ": factors must be in [0, 1], got '" + item + "'");
        if (!go.points.empty() && !(g > go.points.back().first))
            throw ValueError(what + ": gradient magnitudes must be strictly increasing, got '" + item + "'");
        go.points.push_back({g, a});
    }
    if (go.points.empty()) throw ValueError(what + ": no points");
    return go;
}

} // namespace brume
