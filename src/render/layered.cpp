#include "brume/render/layered.h"
#include "brume/render/iso.h"
#include "cell_math.h"
#include "composite.h"
#include "describe.h"
#include "brume/render/phase.h"
#include "brume/render/preintegrate.h"
#include "brume/render/profile.h"
#include "inscatter.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace brume {
namespace {

const double kInf = std::numeric_limits<double>::infinity();


// exp(-tau) per channel, one exp where the channels agree (a grey medium, the common case).
inline glm::dvec3 expNeg(const glm::dvec3& tau)
{
    if (tau.x == tau.y && tau.x == tau.z) return glm::dvec3(std::exp(-tau.x));
    return {std::exp(-tau.x), std::exp(-tau.y), std::exp(-tau.z)};
}

struct LayerRay {  // one camera ray through one layer
    CellRay r;
    RayProfile profile;
    const Medium* medium = nullptr;
    bool absorbs = false;       // the provider's answers, asked once per ray
    bool proportional = false;  // absorbs, with extinction and emission constants times the value
    bool shaped = false;        // emits, but not proportionally: its emission is integrated per point
    mutable size_t cursor = 0;  // where the last lookup was (profile.h)
    // The value on the current piece [pa, pb] as one cubic in t (pieces lie inside one segment), so that
    // the many lookups a piece makes cost a polynomial each: set by beginPiece for layers that are not
    // proportional.
    mutable double pa = 0.0, pb = -1.0, f0 = 0.0, d1 = 0.0, d2 = 0.0, d3 = 0.0, h = 1.0;
    mutable bool present = false;
    double at(double t) const { return profile.to(t, r, cursor); }
    double value(double t) const
    {
        if (t >= pa && t <= pb) {
            const double u = t - pa;
            return f0 + u * (d1 + (u - h) * (d2 + (u - 2.0 * h) * d3));
        }
        return profile.value(t, r, cursor);
    }
    bool covers(double t) const { return t >= pa && t <= pb ? present : profile.covers(t, cursor); }
    // The value at t of the segment holding `inside` (a point of the piece t belongs to).
    double valueIn(double t, double inside) const
    {
        if (t >= pa && t <= pb && inside >= pa && inside <= pb) return value(t);
        return profile.valueIn(t, inside, r, cursor);
    }
    void beginPiece(double a, double b) const
    {
        pb = -1.0;  // value() below reads the profile
        present = profile.covers(0.5 * (a + b), cursor);
        h = (b - a) / 3.0;
        const double mid = 0.5 * (a + b);
        if (!present || !(h > 0.0)) {
            f0 = d1 = d2 = d3 = 0.0;
        } else if (profile.constantAt(mid, cursor)) {
            // A constant segment: its neighbour's value at b may differ (nearest voxels).
            f0 = profile.value(mid, r, cursor);
            d1 = d2 = d3 = 0.0;
        } else {
            // A cell: the trilinear value is continuous across its faces, so the samples at a and b may
            // come from the neighbouring segments.
            const double v0 = value(a), v1 = value(a + h), v2 = value(a + 2.0 * h), v3 = value(b);
            f0 = v0;
            d1 = (v1 - v0) / h;
            d2 = (v2 - 2.0 * v1 + v0) / (2.0 * h * h);
            d3 = (v3 - 3.0 * v2 + 3.0 * v1 - v0) / (6.0 * h * h * h);
        }
        pa = a;
        pb = b;
    }
    // Optical depth over [a, b], inside one piece. Between the grid's segments there is nothing, whatever a
    // provider would say of the value 0 there: the walk skips empty space.
    glm::dvec3 depth(const MediumCoeffs& m, double a, double b) const
    {
        if (proportional) return m.sigmaT * (at(b) - at(a));
        if (!covers(0.5 * (a + b))) return glm::dvec3(0.0);
        return medium->depth([this](double t) { return value(t); }, a, b);
    }
};

// Every layer's profile along one ray, and where the ray cuts: per-thread scratch, reused by every ray.
struct SurfaceHit {  // where a layer's value crosses one of its isosurfaces (RayContext::isosurfaces)
    double t;
    size_t layer, surface;  // layer kSlicePlane: the frame's slice plane
};
constexpr size_t kSlicePlane = ~size_t(0);

struct Walk {
    std::vector<LayerRay> rays;
    std::vector<double> ts;
    std::vector<SurfaceHit> surfaces;  // in order along the ray; each t is also in ts
    double cellsPerT = 0.0;
    double tEnd = kInf;  // past it the ray is below the threshold

    // cutAtKnots: add the t where a provider's knot value is crossed (the exact integrator's pieces); the
    // fixed-step methods sample and need no cuts. [from, to]: a window of the ray (the fixed-step kernels).
    void record(const LayeredContext& lc, const glm::dvec3& o, const glm::dvec3& d, WalkCounters& counters, bool cutAtKnots,
                double from = 0.0, double to = kInf, double tmax = kInf)
    {
        const size_t n = lc.layers.size();
        rays.resize(n);
        ts.clear();
        surfaces.clear();
        cellsPerT = 0.0;
        tEnd = std::min(to, tmax);  // tmax: a surface ends the ray there
        const bool whole = from == 0.0 && to == kInf;  // a window's integrals start at its own start
        // Absorbing layers first: each stops once its own transmittance is below the threshold in every
        // channel, which bounds the product; the others are walked only that far.
        for (int pass = 0; pass < 2; ++pass) {
            for (size_t v = 0; v < n; ++v) {
                const RayContext& c = lc.layers[v];
                const bool absorbs = c.medium->absorbs();
                if (absorbs != (pass == 0)) continue;
                LayerRay& lr = rays[v];
                lr.medium = c.medium.get();
                lr.absorbs = absorbs;
                lr.proportional = absorbs && c.proportional;
                lr.shaped = c.medium->emits() && !c.proportional;
                lr.cursor = 0;
                lr.pb = -1.0;
                lr.r = toCellRay(*c.vol, c.filter, o, d);
                const double sigmaMin = std::min(c.m.sigmaT.x, std::min(c.m.sigmaT.y, c.m.sigmaT.z));
                const double stopAt = whole && absorbs && !lc.backToFront && lc.threshold > 0.0 && sigmaMin > 0.0
                                          ? -std::log(lc.threshold) / sigmaMin
                                          : kInf;  // back to front walks the whole ray
                tEnd = std::min(tEnd, recordProfile(*c.vol, c.filter, lr.r, stopAt, from, tEnd, lr.profile, counters));
                lr.profile.boundaries(ts);
                if (cutAtKnots && !c.knots.empty()) lr.profile.crossings(c.knots, lr.r, ts);
                if (cutAtKnots && c.isosurfaces)
                    for (size_t s = 0; s < c.isoValues.size(); ++s) {
                        thread_local std::vector<double> at, one(1);
                        at.clear();
                        one[0] = c.isoValues[s];
                        lr.profile.crossings(one, lr.r, at);
                        for (double t : at) {
                            surfaces.push_back({t, v, s});
                            ts.push_back(t);
                        }
                    }
                cellsPerT = std::max(cellsPerT, glm::length(lr.r.d));
            }
        }
        if (cutAtKnots && lc.slice) {
            // The slice plane, where the ray crosses it inside the volume's box.
            const double dn = glm::dot(d, lc.slice->normal);
            const double t = dn != 0.0 ? glm::dot(lc.slice->point - o, lc.slice->normal) / dn : -1.0;
            const glm::dvec3 x = o + t * d, &lo = lc.slice->lo, &hi = lc.slice->hi;
            if (t > 0.0 && t >= from && t < std::min(to, tEnd) && x.x >= lo.x && x.y >= lo.y && x.z >= lo.z && x.x <= hi.x &&
                x.y <= hi.y && x.z <= hi.z) {
                surfaces.push_back({t, kSlicePlane, 0});
                ts.push_back(t);
            }
        }
        std::sort(ts.begin(), ts.end());
        ts.erase(std::unique(ts.begin(), ts.end()), ts.end());
        std::sort(surfaces.begin(), surfaces.end(), [](const SurfaceHit& a, const SurfaceHit& b) { return a.t < b.t; });
        while (!ts.empty() && ts.back() > tEnd) ts.pop_back();
    }

    // The same from a to t where each proportional layer's integral up to a is known: startAt[v].
    glm::dvec3 depthFrom(const LayeredContext& lc, const double* startAt, double a, double t) const
    {
        glm::dvec3 tau(0.0);
        for (size_t v = 0; v < rays.size(); ++v) {
            if (rays[v].proportional) tau += lc.layers[v].m.sigmaT * (rays[v].at(t) - startAt[v]);
            else if (rays[v].absorbs) tau += rays[v].depth(lc.layers[v].m, a, t);
        }
        return tau;
    }

    // Optical depth of every absorbing layer together over [a, b].
    glm::dvec3 depth(const LayeredContext& lc, double a, double b) const
    {
        glm::dvec3 tau(0.0);
        for (size_t v = 0; v < rays.size(); ++v)
            if (rays[v].absorbs) tau += rays[v].depth(lc.layers[v].m, a, b);
        return tau;
    }
};

Walk& scratch()
{
    thread_local Walk w;
    return w;
}

// The light scattered towards the camera at t per unit extinction: the mixture's albedo at t (each layer's
// scattering weighted by its phase function) times the light's radiance and transmittance. The values are
// those of the piece holding `inside`, also at its ends (where the nearest filter's neighbours differ).
// A shadow ray that would run inside a cell face of any layer is taken from a point moved by `side` into
// the piece being integrated, as in the one-volume kernel.
glm::dvec3 sourceAt(const LayeredContext& lc, const Walk& w, size_t k, const glm::dvec3& o, const glm::dvec3& d, double t,
                    double inside, double side, bool* onFace, WalkCounters& counters)
{
    ++counters.inscatter;
    glm::dvec3 x = o + t * d, toLight, radiance;
    double dist;
    if (!lightGeometry(lc.lights[k], x, toLight, dist, radiance)) return glm::dvec3(0.0);
    for (size_t v = 0; v < w.rays.size(); ++v) {
        const CellRay& cr = w.rays[v].r;
        if (!w.rays[v].absorbs ||
            !grazesFace(cr.o + t * cr.d, glm::dmat3(lc.layers[v].vol->indexFromWorld) * toLight))
            continue;
        if (onFace) *onFace = true;
        t += side;
        x = o + t * d;
        break;
    }
    glm::dvec3 scatter(0.0), extinction(0.0);
    for (size_t v = 0; v < w.rays.size(); ++v) {
        if (!w.rays[v].absorbs) continue;
        const Medium& med = *lc.layers[v].medium;
        const double value = w.rays[v].valueIn(t, inside);
        if (value <= 0.0) continue;
        extinction += med.extinction(value);
        if (med.scatters()) scatter += med.scattering(value, x, lc.filter, counters) * hgPhase(glm::dot(-toLight, -d), med.g());
    }
    if (!positive(scatter)) return glm::dvec3(0.0);
    glm::dvec3 albedo(extinction.x > 0 ? scatter.x / extinction.x : 0.0, extinction.y > 0 ? scatter.y / extinction.y : 0.0,
                      extinction.z > 0 ? scatter.z / extinction.z : 0.0);
    return albedo * radiance * transmittanceToLight(lc, k, x, toLight, dist, counters);
}

} // namespace

glm::dvec3 shapedTransmittance(const RayContext& c, const glm::dvec3& o, const glm::dvec3& d, double tmax, WalkCounters& counters)
{
    thread_local LayerRay lr;
    thread_local std::vector<double> ts;
    lr.medium = c.medium.get();
    lr.absorbs = true;
    lr.proportional = false;
    lr.cursor = 0;
    lr.pb = -1.0;
    lr.r = toCellRay(*c.vol, c.filter, o, d);
    recordProfile(*c.vol, c.filter, lr.r, kInf, 0.0, tmax, lr.profile, counters);
    ts.clear();
    lr.profile.boundaries(ts);
    if (!c.knots.empty()) lr.profile.crossings(c.knots, lr.r, ts);
    std::sort(ts.begin(), ts.end());
    glm::dvec3 tau(0.0);
    const double stop = c.threshold > 0.0 ? -std::log(c.threshold) : kInf;  // every channel below the threshold
    for (size_t k = 0; k + 1 < ts.size() && std::min(tau.x, std::min(tau.y, tau.z)) < stop; ++k) {
        if (!(ts[k + 1] > ts[k])) continue;
        // The piece's own values: at a constant segment's end the profile holds the next segment's value,
        // which differs for nearest voxels.
        lr.beginPiece(ts[k], ts[k + 1]);
        tau += lr.depth(c.m, ts[k], ts[k + 1]);
    }
    return expNeg(tau);
}

glm::dvec3 transmittanceToLight(const LayeredContext& lc, size_t k, const glm::dvec3& x, const glm::dvec3& toLight,
                                double dist, WalkCounters& counters)
{
    glm::dvec3 T(1.0);
    for (const RayContext& c : lc.layers) {
        if (!c.medium->absorbs()) continue;
        glm::dvec3 index(c.vol->indexFromWorld * glm::dvec4(x, 1.0));
        T *= lightTransmittance(c, c.lights[k], x, index, toLight, dist, counters);
    }
    return T;
}

namespace {

// The emission of the shaped emitters (emission grids, transfer functions) over [a, b] inside one piece,
// per unit of the transmittance at a: the integral of exp(-tau(a, t)) e(t) dt by 3-point Gauss-Legendre,
// exact for polynomials of degree 5. Inside a piece e is smooth (pieces end where a transfer function has
// a kink) and at most one cell long; what 3 nodes miss is then chiefly the attenuation's curvature, a
// relative error of about tau^6 / 2016000 for a piece of optical depth tau (the Gauss-Legendre remainder
// for exp), so a piece is halved while tau > kMaxPieceDepth (at most 8 times): below 2.3e-8 relative.
constexpr double kMaxPieceDepth = 0.6;
// startAt: each proportional layer's integral up to a.
// A shaped layer's emission at t (shaded where the plan says so).
glm::dvec3 emissionAt(const LayeredContext& lc, const LayerRay& lr, size_t v, const glm::dvec3& o, const glm::dvec3& d, double t,
                      WalkCounters& counters)
{
    ++counters.emissionLookups;
    const double value = lr.value(t);
    const glm::dvec3 e = lr.medium->emission(value);
    const RayContext& c = lc.layers[v];
    if (!c.shaded) return e;
    const glm::dvec3 x = o + t * d;
    return shadeEmission(lc.shading, e, lr.medium->extinction(value).x, worldGradient(*c.vol, c.filter, x, lc.shading.smoothNormals), x, d);
}

glm::dvec3 shapedEmission(const LayeredContext& lc, const Walk& w, const glm::dvec3& o, const glm::dvec3& d, const double* startAt,
                          double a, double b, const glm::dvec3& tau, int level, WalkCounters& counters)
{
    if (level < 8 && std::max(tau.x, std::max(tau.y, tau.z)) > kMaxPieceDepth) {
        const double mid = 0.5 * (a + b);
        const glm::dvec3 left = w.depthFrom(lc, startAt, a, mid);
        // Each level's integrals at its midpoint, in per-thread scratch (no allocation per ray once grown).
        thread_local std::vector<double> scratch;
        const size_t n = w.rays.size();
        if (scratch.size() < 8 * n) scratch.resize(8 * n);
        double* atMid = scratch.data() + size_t(level) * n;
        for (size_t v = 0; v < n; ++v) atMid[v] = w.rays[v].proportional ? w.rays[v].at(mid) : 0.0;
        return shapedEmission(lc, w, o, d, startAt, a, mid, left, level + 1, counters) +
               expNeg(left) * shapedEmission(lc, w, o, d, atMid, mid, b, tau - left, level + 1, counters);
    }
    const double mid = 0.5 * (a + b), half = 0.5 * (b - a), off = 0.7745966692414834 * half;
    const double ts[3] = {mid - off, mid, mid + off}, weights[3] = {5.0 / 9.0 * half, 8.0 / 9.0 * half, 5.0 / 9.0 * half};
    glm::dvec3 L(0.0);
    for (int i = 0; i < 3; ++i) {
        glm::dvec3 e(0.0);
        for (size_t v = 0; v < w.rays.size(); ++v) {
            const LayerRay& lr = w.rays[v];
            if (lr.shaped && lr.covers(ts[i])) e += emissionAt(lc, lr, v, o, d, ts[i], counters);
        }
        if (positive(e)) L += weights[i] * expNeg(w.depthFrom(lc, startAt, a, ts[i])) * e;
    }
    return L;
}

} // namespace

namespace {

// The layered kernels record a ray in windows of kWindowCells cells of the finest layer where some
// layer absorbs without a closed-form stop (a transfer function: the walk cannot know where the ray turns
// opaque), so that a ray that turns opaque early records little past that point; otherwise in one go.
constexpr double kWindowCells = 48.0;

struct Windows {
    bool on = false;
    double length = kInf;  // in t
    double end = kInf;     // past it no layer holds anything
};

Windows windowsFor(const LayeredContext& lc, const glm::dvec3& o, const glm::dvec3& d)
{
    Windows w;
    if (lc.backToFront || !(lc.threshold > 0.0)) return w;
    for (const RayContext& c : lc.layers) w.on = w.on || (c.medium->absorbs() && !c.proportional);
    if (!w.on) return w;
    double cellsPerT = 0.0, end = 0.0;
    for (const RayContext& c : lc.layers) {
        cellsPerT = std::max(cellsPerT, glm::length(glm::dmat3(c.vol->indexFromWorld) * d));
        glm::dvec3 lo, hi;
        c.vol->densityBoundsWorld(c.filter == Filter::Trilinear, lo, hi);
        double t0 = 0.0, t1 = kInf;
        if (clipToBox(o, d, lo, hi, t0, t1)) end = std::max(end, t1);
    }
    w.length = kWindowCells / std::max(cellsPerT, 1e-300);
    w.end = end;
    return w;
}

} // namespace

RayResult traceLayers(const LayeredContext& lc, const glm::dvec3& o, const glm::dvec3& d, bool scatter, WalkCounters& counters,
                      double tmax)
{
    Walk& w = scratch();
    const Windows win = windowsFor(lc, o, d);
    const size_t n = lc.layers.size();
    Compositor out(lc.backToFront, lc.threshold);
    auto depth = [&](double a, double b) { return w.depth(lc, a, b); };
    thread_local std::vector<SourceSample> last;
    thread_local std::vector<double> start, end;  // each proportional layer's integral up to the piece's ends
    if (scatter) last.assign(lc.lights.size(), SourceSample{std::numeric_limits<double>::quiet_NaN(), glm::dvec3(0.0)});
    // An isosurface crossing (shaded, lit through exact shadow rays) or the slice plane (unlit), composited
    // over what lies behind it.
    auto compositeSurface = [&](const SurfaceHit& hit) {
        const glm::dvec3 x = o + hit.t * d;
        glm::dvec3 own, Tp;
        if (hit.layer == kSlicePlane) {
            const SlicePaint& p = *lc.slice;
            glm::dvec3 q(p.vol->indexFromWorld * glm::dvec4(x, 1.0));
            if (lc.filter == Filter::Nearest) q += 0.5;
            own = p.opacity * p.colorAt(densityAtCell(p.vol->tree, lc.filter, q));
            Tp = glm::dvec3(1.0 - p.opacity);
        } else {
            const RayContext& c = lc.layers[hit.layer];
            const IsoSurface& iso = (*c.isosurfaces)[hit.surface];
            glm::dvec3 g = worldGradient(*c.vol, c.filter, x, lc.shading.smoothNormals);
            const double len = glm::length(g);
            const glm::dvec3 nrm = len > 0.0 ? (glm::dot(g, d) > 0.0 ? -g / len : g / len) : -d;
            // Lit through every absorbing layer (exact shadow rays) and every layer's surfaces on the way.
            thread_local DvrShading lit;
            lit = lc.shading;
            for (size_t l = 0; l < lit.lights.size(); ++l) {
                glm::dvec3 toLight, radiance;
                double dist;
                if (!lightGeometry(lit.lights[l], x, toLight, dist, radiance)) continue;
                glm::dvec3 T = transmittanceToLight(lc, l, x, toLight, dist, counters);
                const double off = 1e-3 / std::max(w.cellsPerT, 1e-300);
                for (const RayContext& sc : lc.layers) {
                    if (!sc.isosurfaces) continue;
                    isoCrossings(*sc.vol, sc.filter, sc.isoValues, x + off * toLight, toLight, [&](const IsoHit& sh) {
                        if (sh.t >= dist - off) return false;
                        T *= 1.0 - (*sc.isosurfaces)[sh.surface].opacity;
                        return std::max(T.x, std::max(T.y, T.z)) > 0.0;
                    }, counters);
                }
                lit.lights[l].radiance *= T;
            }
            own = iso.opacity * shadeSurface(lit, iso.color, nrm, x, d);
            Tp = glm::dvec3(1.0 - iso.opacity);
        }
        out.add(own, Tp);
    };
    bool opaque = false;
    for (double from = 0.0; !opaque && from < tmax; from += win.length) {
        const double to = win.on ? from + win.length : kInf;
        w.record(lc, o, d, counters, true, from, to, tmax);
        bool shaped = false;
        for (const LayerRay& lr : w.rays) shaped = shaped || lr.shaped;
        const double nudge = 1e-6 / std::max(w.cellsPerT, 1e-300);
        start.assign(n, 0.0);  // a window's integrals start at its start
        end.assign(n, 0.0);
        size_t nextSurface = 0;
        for (size_t k = 0; k + 1 < w.ts.size(); ++k) {
            const double a = w.ts[k], b = w.ts[k + 1];
            const int pieces = scatter || shaped ? int(std::min(1e6, std::max(1.0, std::ceil((b - a) * w.cellsPerT)))) : 1;
            for (int i = 0; i < pieces; ++i) {
                const double pa = a + (b - a) * i / pieces, pb = i + 1 == pieces ? b : a + (b - a) * (i + 1) / pieces;
                const double mid = 0.5 * (pa + pb);
                glm::dvec3 tau(0.0), E(0.0), own(0.0);  // own: the piece's radiance per unit transmittance in front
                bool constant = true;  // every layer's value constant over the piece (nearest, tiles, gaps)
                for (size_t v = 0; v < n; ++v) {
                    const LayerRay& lr = w.rays[v];
                    if (lr.absorbs && !lr.proportional) lr.beginPiece(pa, pb);  // many lookups per piece: one cubic
                    if (lr.proportional) {
                        start[v] = end[v];
                        end[v] = lr.at(pb);
                        const double I = end[v] - start[v];
                        tau += lc.layers[v].m.sigmaT * I;
                        E += lc.layers[v].m.emission * I;
                    } else if (lr.absorbs) {
                        tau += lr.depth(lc.layers[v].m, pa, pb);
                    }
                    if (shaped) constant = constant && (!lr.profile.covers(mid, lr.cursor) || lr.profile.constantAt(mid, lr.cursor));
                }
                if (shaped) {
                    if (constant) {
                        // Every value constant: emission is distributed like the extinction, closed form below.
                        for (size_t v = 0; v < n; ++v) {
                            const LayerRay& lr = w.rays[v];
                            if (lr.shaped && lr.covers(mid)) E += emissionAt(lc, lr, v, o, d, mid, counters) * (pb - pa);
                        }
                    } else {
                        own += shapedEmission(lc, w, o, d, start.data(), pa, pb, tau, 0, counters);
                    }
                }
                if (scatter && positive(tau))
                    for (size_t l = 0; l < lc.lights.size(); ++l) {
                        auto src = [&](double t) { return sourceAt(lc, w, l, o, d, t, mid, nudge, nullptr, counters); };
                        SourceSample& sa = last[l];
                        // Within an interval every value is one function, so a piece's start is the previous
                        // piece's end; where an interval starts, the values may jump (nearest): taken afresh.
                        if (sa.t != pa || i == 0) sa = {pa, src(pa)};
                        bool onFace = false;
                        SourceSample sb{pb, sourceAt(lc, w, l, o, d, pb, mid, -nudge, &onFace, counters)};
                        own += inscatterPiece(sa, sb, tau, src, depth, lc.inscatter, 0, counters.inscatterLimited);
                        sa = onFace ? SourceSample{std::numeric_limits<double>::quiet_NaN(), glm::dvec3(0.0)} : sb;
                    }
                // Emission distributed like the extinction inside the piece: exact for one volume.
                if (positive(E))
                    for (int c = 0; c < 3; ++c) own[c] += E[c] * (tau[c] > 0.0 ? -std::expm1(-tau[c]) / tau[c] : 1.0);
                const glm::dvec3 Tp = expNeg(tau);
                out.add(own, Tp);
            }
            // Surfaces up to where this interval ends, in front of what lies behind it.
            while (nextSurface < w.surfaces.size() && w.surfaces[nextSurface].t <= b) compositeSurface(w.surfaces[nextSurface++]);
            if (out.opaque()) {
                opaque = true;
                break;
            }
        }
        // Surfaces past the window's last interval (a slice plane in empty space behind the data).
        while (!opaque && nextSurface < w.surfaces.size()) compositeSurface(w.surfaces[nextSurface++]);
        if (!win.on || to >= win.end) break;
    }
    return out.result();
}

SampleOptics sampleOptics(const LayeredContext& lc, const double* values, const glm::dvec3& x, const glm::dvec3& d,
                          WalkCounters& counters)
{
    SampleOptics s;
    for (size_t v = 0; v < lc.layers.size(); ++v) {
        if (values[v] <= 0.0) continue;
        const RayContext& c = lc.layers[v];
        const Medium& med = *c.medium;
        glm::dvec3 kappa = med.extinction(values[v]), grad(0.0);
        double factor = 1.0;
        if (c.shaded || c.gradientOpacity) grad = worldGradient(*c.vol, c.filter, x, lc.shading.smoothNormals);
        if (c.gradientOpacity) {
            factor = c.gradientOpacity->at(glm::length(grad));
            kappa *= factor;
        }
        s.sigmaT += kappa;
        if (med.emits()) {
            if (!med.absorbs()) ++counters.emissionLookups;
            glm::dvec3 e = med.emission(values[v]) * factor;
            if (c.shaded) e = shadeEmission(lc.shading, e, kappa.x, grad, x, d);
            s.source += e;
        }
    }
    return s;
}

void closeStep(const SampleOptics& s, double h, glm::dvec3& own, glm::dvec3& Tp)
{
    for (int c = 0; c < 3; ++c) {
        const double tau = s.sigmaT[c] * h;
        own[c] = s.sigmaT[c] > 0.0 ? s.source[c] / s.sigmaT[c] * -std::expm1(-tau) : s.source[c] * h;
        Tp[c] = std::exp(-tau);
    }
}


RayResult marchLayers(const LayeredContext& lc, const glm::dvec3& o, const glm::dvec3& d, double stepVoxels, double jitter,
                      bool scatter, WalkCounters& counters, double tmax)
{
    Walk& w = scratch();
    Compositor out(lc.backToFront, lc.threshold);
    const Windows win = windowsFor(lc, o, d);
    const size_t n = lc.layers.size();
    thread_local std::vector<double> values;
    values.resize(n);
    for (double from = 0.0; from < tmax; from += win.length) {
        const double to = win.on ? from + win.length : kInf;
        w.record(lc, o, d, counters, false, from, to, tmax);
        const double h = stepVoxels / w.cellsPerT;
        for (size_t k = 0; k + 1 < w.ts.size(); ++k) {
            const double a = w.ts[k], b = w.ts[k + 1], mid = 0.5 * (a + b);
            bool any = false;  // the intervals between every layer's segments hold nothing
            for (size_t v = 0; v < n && !any; ++v) any = w.rays[v].profile.covers(mid, w.rays[v].cursor);
            if (!any) continue;
            const bool goesOn = forEachStep(a, b, 0.0, h, jitter, [&](double t) {
                ++counters.samples;
                for (size_t v = 0; v < n; ++v) values[v] = w.rays[v].value(t);
                SampleOptics s = sampleOptics(lc, values.data(), o + t * d, d, counters);
                if (scatter)
                    for (size_t l = 0; l < lc.lights.size(); ++l) s.source += s.sigmaT * sourceAt(lc, w, l, o, d, t, t, 0.0, nullptr, counters);
                glm::dvec3 own, Tp;
                closeStep(s, h, own, Tp);
                out.add(own, Tp);
                return !out.opaque();
            });
            if (!goesOn) return out.result();
        }
        if (!win.on || to >= win.end) break;
    }
    return out.result();
}

RayResult preintegratedMarch(const LayeredContext& lc, const PreIntegrationTable& table, const glm::dvec3& o, const glm::dvec3& d,
                             double jitter, WalkCounters& counters)
{
    Walk& w = scratch();
    Compositor out(lc.backToFront, lc.threshold);
    const Windows win = windowsFor(lc, o, d);
    const double h = table.segment();
    // Segments [t_j, t_j + h], t_j = (j + jitter) h, each read once: those overlapping an interval the
    // layer covers (the value is 0 at a segment's end outside it, as the table assumes it linear to there).
    // A window holds the segments that start in it, recorded one segment further for their back values.
    double done = -kInf;  // segments with j <= done are composited
    for (double from = 0.0;; from += win.length) {
        const double to = win.on ? from + win.length : kInf;
        w.record(lc, o, d, counters, false, from, to + h);
        const LayerRay& lr = w.rays[0];
        for (size_t k = 0; k + 1 < w.ts.size(); ++k) {
            const double a = w.ts[k], b = std::min(w.ts[k + 1], to);
            if (!(b > a) || !lr.profile.covers(0.5 * (a + w.ts[k + 1]), lr.cursor)) continue;
            for (double j = std::max(done + 1.0, std::floor(a / h - jitter)); (j + jitter) * h < b; ++j) {
                const double tf = (j + jitter) * h;
                if (tf + h <= a) continue;
                done = j;
                ++counters.samples;
                glm::dvec3 tau, own;
                table.lookup(std::max(0.0, lr.value(tf)), std::max(0.0, lr.value(tf + h)), tau, own);
                const glm::dvec3 Tp = expNeg(tau);
                out.add(own, Tp);
                if (out.opaque()) return out.result();
            }
        }
        if (!win.on || to >= win.end) break;
    }
    return out.result();
}

} // namespace brume
