#include "brume/render/iso.h"
#include "brume/render/integrator.h"
#include "brume/volume/volume.h"
#include "cell_math.h"
#include "composite.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace brume {
namespace {

struct IsoVisitor {
    const Volume& vol;
    const CellRay& r;
    const glm::dvec3& d;  // the world direction
    bool trilinear;
    const std::vector<double>& values;
    const std::function<bool(const IsoHit&)>& visit;
    // Nearest: each isovalue's side (value above it) at the end of the last segment, and where that was.
    std::vector<char> above;
    double lastEnd = -1.0;
    int lastAxis = 2;  // the axis of the face the last segment ended on (nearest)
    bool stopped = false;

    bool skip(const Range& range) const
    {
        // Nearest: only ranges below every isovalue, where the sides are those of empty space.
        if (!trilinear) return double(range.hi) < values.front();
        for (double v : values)
            if (v >= range.lo && v <= range.hi) return false;
        return true;
    }

    glm::dvec3 worldNormal(const glm::dvec3& gIndex) const
    {
        glm::dvec3 n = glm::transpose(glm::dmat3(vol.indexFromWorld)) * gIndex;
        const double len = glm::length(n);
        if (!(len > 0.0)) return -d;
        n /= len;
        return glm::dot(n, d) > 0.0 ? -n : n;
    }

    bool emit(double t, size_t s, const glm::dvec3& gIndex)
    {
        IsoHit h;
        h.t = t;
        h.surface = s;
        h.normal = worldNormal(gIndex);
        if (!visit(h)) stopped = true;
        return !stopped;
    }

    // Nearest: the face at t between a stretch whose sides were `above` and one of value v.
    bool faces(double t, double v, int axis)
    {
        for (size_t s = 0; s < values.size(); ++s) {
            const bool now = v >= values[s];
            if (now == bool(above[s])) continue;
            above[s] = now;
            glm::dvec3 g(0.0);
            g[axis] = now ? 1.0 : -1.0;  // along the ray's side of the face, the sign fixed by worldNormal
            if (!emit(t, s, g * (r.d[axis] >= 0 ? 1.0 : -1.0))) return false;
        }
        return true;
    }

    // The axis of the cell face nearest to cell-space point p (where a segment starts or ends).
    static int faceAxis(const glm::dvec3& p)
    {
        int best = 0;
        double gap = 1e300;
        for (int k = 0; k < 3; ++k) {
            const double g = std::abs(p[k] - std::round(p[k]));
            if (g < gap) { gap = g; best = k; }
        }
        return best;
    }

    bool constantNearest(double t0, double t1, float v)
    {
        // Something below every isovalue (empty space, skipped nodes) lay between the last segment and this.
        if (lastEnd >= 0.0 && t0 > lastEnd + 1e-9 * (1.0 + t0) && !faces(lastEnd, 0.0, lastAxis)) return false;
        if (!faces(t0, v, faceAxis(r.o + t0 * r.d))) return false;
        lastEnd = t1;
        lastAxis = faceAxis(r.o + t1 * r.d);
        return true;
    }

    bool constant(double t0, double t1, float v)
    {
        if (!trilinear) return constantNearest(t0, t1, v);
        for (size_t s = 0; s < values.size(); ++s)
            if (double(v) == values[s] && !emit(t0, s, glm::dvec3(0.0))) return false;  // on the surface: degenerate
        return true;
    }

    bool cell(double t0, double t1, const Coord& ijk, const float* c)
    {
        if (!trilinear) return constantNearest(t0, t1, c[0]);
        float lo = c[0], hi = c[0];
        for (int k = 1; k < 8; ++k) {
            lo = std::min(lo, c[k]);
            hi = std::max(hi, c[k]);
        }
        const glm::dvec3 base = r.o - glm::dvec3(ijk.x, ijk.y, ijk.z);
        const CellCubic cubic(c, base, r.d, t0, t1);
        double cuts[4];
        const int n = monotonePieces(cubic, cuts);
        // Every crossing in the cell, of every isovalue, in order along the ray.
        struct Found {
            double u;
            size_t s;
        } found[12];
        int count = 0;
        for (size_t s = 0; s < values.size() && count < 12; ++s) {
            const double k = values[s];
            if (k < lo || k > hi) continue;
            for (int p = 0; p + 1 < n && count < 12; ++p) {
                const double u0 = cuts[p], u1 = cuts[p + 1], g0 = cubic.at(u0), g1 = cubic.at(u1);
                if (g0 == k) {
                    // On the surface at the piece's start: a hit unless the previous piece ended there.
                    if (p == 0 || cubic.at(cuts[p - 1]) != k) found[count++] = {u0, s};
                } else if ((g0 < k && g1 > k) || (g0 > k && g1 < k)) {
                    found[count++] = {crossingIn(cubic, u0, u1, g0, g1, k), s};
                } else if (g1 == k && p + 2 == n) {
                    found[count++] = {u1, s};  // at the cell's end (the next cell starts off the surface)
                }
            }
        }
        std::sort(found, found + count, [](const Found& a, const Found& b) { return a.u < b.u; });
        for (int i = 0; i < count; ++i) {
            const double t = t0 + found[i].u;
            // The next cell reports a root at its own start where this one ended on it: keep the first.
            if (t <= lastHit) continue;
            lastHit = t;
            if (!emit(t, found[i].s, lerp3Gradient(c, base + t * r.d))) return false;
        }
        return true;
    }
    double lastHit = -1.0;
};

// The stepped search a fixed-step ray caster makes: the field sampled at t = (k + jitter) h inside the cells
// the walk visits (the same node skipping), a crossing placed between two samples on opposite sides of an
// isovalue by the secant through them. It misses a surface crossed twice between two samples, and places
// the others to second order in h.
struct SteppedVisitor {
    const Volume& vol;
    const CellRay& r;
    const glm::dvec3& d;
    const std::vector<double>& values;
    const std::function<bool(const IsoHit&)>& visit;
    double h, jitter;
    double prevT = -1.0, prevF = 0.0, lastEnd = -1.0;
    bool havePrev = false, stopped = false;

    bool skip(const Range& range) const
    {
        for (double v : values)
            if (v >= range.lo && v <= range.hi) return false;
        return true;
    }
    bool sample(double t, double f)
    {
        if (havePrev)
            for (size_t s = 0; s < values.size(); ++s) {
                const double k = values[s];
                if ((prevF < k) == (f < k)) continue;
                IsoHit hit;
                hit.t = prevT + (t - prevT) * (k - prevF) / (f - prevF);
                hit.surface = s;
                const glm::dvec3 x = r.o + hit.t * r.d;  // cell space = index space (trilinear)
                const glm::dvec3 g = glm::transpose(glm::dmat3(vol.indexFromWorld)) * gradientAtCell(vol.tree, Filter::Trilinear, x);
                const double len = glm::length(g);
                hit.normal = len > 0.0 ? (glm::dot(g, d) > 0.0 ? -g / len : g / len) : -d;
                if (!visit(hit)) {
                    stopped = true;
                    return false;
                }
            }
        prevT = t;
        prevF = f;
        havePrev = true;
        return true;
    }
    // Samples of f on [t0, t1), the first at t0 where the walk comes from a stretch it passed over.
    template <class F>
    bool samples(double t0, double t1, const F& f)
    {
        if (t0 > lastEnd + 1e-9 * (1.0 + t0) && !sample(t0, f(t0))) return false;
        lastEnd = t1;
        return forEachStep(t0, t1, 0.0, h, jitter, [&](double t) { return t == t0 || sample(t, f(t)); });
    }
    bool constant(double t0, double t1, float v) { return samples(t0, t1, [&](double) { return double(v); }); }
    bool cell(double t0, double t1, const Coord& ijk, const float* c)
    {
        const glm::dvec3 base = r.o - glm::dvec3(ijk.x, ijk.y, ijk.z);
        return samples(t0, t1, [&](double t) { return lerp3(c, base + t * r.d); });
    }
};

} // namespace

void isoCrossingsStepped(const Volume& vol, const std::vector<double>& values, const glm::dvec3& o, const glm::dvec3& d,
                         double step, double jitter, const std::function<bool(const IsoHit&)>& visit, TraversalCounters& counters)
{
    if (values.empty()) return;
    const CellRay r = toCellRay(vol, Filter::Trilinear, o, d);
    SteppedVisitor vis{vol, r, d, values, visit, step, jitter};
    TreeWalker<SteppedVisitor> walker(vol.tree, true, vis, counters);
    walker.walk(r, 0.0, std::numeric_limits<double>::infinity());
}

void isoCrossings(const Volume& vol, Filter filter, const std::vector<double>& values, const glm::dvec3& o,
                  const glm::dvec3& d, const std::function<bool(const IsoHit&)>& visit, TraversalCounters& counters)
{
    if (values.empty()) return;
    const CellRay r = toCellRay(vol, filter, o, d);
    IsoVisitor vis{vol, r, d, filter == Filter::Trilinear, values, visit, std::vector<char>(values.size(), 0)};
    TreeWalker<IsoVisitor> walker(vol.tree, filter == Filter::Trilinear, vis, counters);
    walker.walk(r, 0.0, std::numeric_limits<double>::infinity());
    // Nearest: the ray leaves the data above an isovalue: a face where the last segment ended.
    if (!vis.trilinear && !vis.stopped && vis.lastEnd >= 0.0) vis.faces(vis.lastEnd, 0.0, vis.lastAxis);
}

bool firstIsoHit(const Volume& vol, Filter filter, double value, const glm::dvec3& o, const glm::dvec3& d, IsoHit& hit,
                 TraversalCounters& counters)
{
    bool any = false;
    isoCrossings(vol, filter, {value}, o, d, [&](const IsoHit& h) {
        hit = h;
        any = true;
        return false;
    }, counters);
    return any;
}

RayResult traceIsosurfaces(const Volume& vol, Filter filter, const std::vector<IsoSurface>& surfaces, const DvrShading& shading,
                           const glm::dvec3& o, const glm::dvec3& d, double threshold, WalkCounters& counters, IsoHit* first,
                           double step, double jitter)
{
    if (first) first->t = std::numeric_limits<double>::infinity();
    thread_local std::vector<double> values;
    values.clear();
    for (const IsoSurface& s : surfaces) values.push_back(s.value);
    Compositor out(false, threshold);  // front to back, stopping at the threshold or an opaque surface
    // Exact shadow rays: each scene light's radiance times what the surfaces between x and the light let
    // through (the product of 1 - opacity over their crossings), from a point a thousandth of a voxel off
    // the surface towards the light.
    thread_local DvrShading lit;
    const double offset = 1e-3 * std::min(vol.voxelSize.x, std::min(vol.voxelSize.y, vol.voxelSize.z));
    auto visible = [&](const glm::dvec3& x, const glm::dvec3&) -> const DvrShading& {
        if (shading.lights.empty()) return shading;  // the headlight lights what the camera sees
        lit = shading;
        for (Light& l : lit.lights) {
            glm::dvec3 toLight, radiance;
            double dist;
            if (!lightGeometry(l, x, toLight, dist, radiance)) continue;
            double through = 1.0;
            isoCrossings(vol, filter, values, x + offset * toLight, toLight, [&](const IsoHit& s) {
                if (s.t >= dist - offset) return false;
                through *= 1.0 - surfaces[s.surface].opacity;
                return through > 0.0;
            }, counters);
            ++counters.shadowRays;
            l.radiance *= through;
        }
        return lit;
    };
    auto crossings = [&](const std::function<bool(const IsoHit&)>& visit) {
        if (step > 0.0) isoCrossingsStepped(vol, values, o, d, step, jitter, visit, counters);
        else isoCrossings(vol, filter, values, o, d, visit, counters);
    };
    crossings([&](const IsoHit& h) {
        const IsoSurface& s = surfaces[h.surface];
        const glm::dvec3 x = o + h.t * d;
        glm::dvec3 n = h.normal;
        if (shading.smoothNormals && filter == Filter::Trilinear) {
            // The voxels' central differences interpolated: continuous across cell faces, where the exact
            // gradient jumps and draws the voxel grid on the surface.
            const glm::dvec3 g = worldGradient(vol, filter, x, true);
            if (glm::length(g) > 0.0) n = glm::dot(g, d) > 0.0 ? -glm::normalize(g) : glm::normalize(g);
        }
        if (first && std::isinf(first->t)) {
            *first = h;
            first->normal = n;
        }
        out.addSurface(s.opacity, shadeSurface(visible(x, h.normal), s.color, n, x, d));
        return !out.opaque() && s.opacity < 1.0;
    });
    return out.result();
}

} // namespace brume
