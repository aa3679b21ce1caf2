#include "brume/render/integrator.h"
#include "brume/render/surfaces.h"
#include "brume/render/layered.h"
#include "cell_math.h"
#include "inscatter.h"
#include "brume/render/phase.h"
#include "brume/render/shadow_cache.h"

#include <cmath>
#include <cstring>
#include <limits>

namespace brume {
namespace {

// exp(-sigma_t I) - 1 per channel, one transcendental per distinct sigma_t.
inline void expm1Tau(const glm::dvec3& sigmaT, double rhoInt, double* e1)
{
    e1[0] = std::expm1(-sigmaT[0] * rhoInt);
    e1[1] = sigmaT[1] == sigmaT[0] ? e1[0] : std::expm1(-sigmaT[1] * rhoInt);
    e1[2] = sigmaT[2] == sigmaT[0] ? e1[0] : sigmaT[2] == sigmaT[1] ? e1[1] : std::expm1(-sigmaT[2] * rhoInt);
}

// exp(-tau) from e1 = expm1(-tau) where that is exact to the last bits (tau < 0.5, the common thin
// segment); past that 1 + e1 loses T's relative precision (all of it beyond tau = 37), so exp is taken.
inline double segmentT(double sigmaT, double rhoInt, double e1)
{
    double tau = sigmaT * rhoInt;
    return tau < 0.5 ? 1.0 + e1 : std::exp(-tau);
}

// Composites one segment whose density integral is `rhoInt` onto the running result; one expm1 per
// channel serves the emission and, for thin segments, the transmittance.
template <bool Emit>
inline void composite(RayResult& res, const MediumCoeffs& m, double rhoInt)
{
    double e1[3];
    expm1Tau(m.sigmaT, rhoInt, e1);
    for (int c = 0; c < 3; ++c) {
        if (Emit) {
            double seg = m.sigmaT[c] > 0.0 ? m.emission[c] / m.sigmaT[c] * -e1[c] : m.emission[c] * rhoInt;
            res.L[c] += res.T[c] * seg;
        }
        res.T[c] *= segmentT(m.sigmaT[c], rhoInt, e1[c]);
    }
}

inline double maxOf(const glm::dvec3& v) { return std::max(v.x, std::max(v.y, v.z)); }


// What one light contributes along one camera ray that does not change along it.
struct LightOnRay {
    SourceSample last;  // the source at the end of the previous piece
    glm::dvec3 toLight, factor;  // directional lights: albedo * phase * radiance
    bool exact;    // a smooth source (exact shadow rays or the cache, not the march): it is refined
    bool mayGraze; // directional lights: parallel to some cell face
    glm::dvec3 cellLight;  // directional lights: the way to the light in cell space, per world unit
};

// Exact kernels, specialised at compile time for the effects a frame needs.
template <bool Emit, bool Scatter, bool Colored>
struct ExactVisitor {
    const RayContext& ctx;
    const CellRay& r;
    glm::dvec3 o, d;  // the world ray, for shadow rays
    double cellsPerT;  // cells crossed per unit of t
    WalkCounters& counters;
    std::vector<LightOnRay>* lights;  // per light, for this ray
    glm::dvec3 albedo;                // sigma_s / sigma_t
    RayResult res;

    bool cachedOnly;  // every light reads a transmittance cache that is trilinear in each dual cell

    bool constant(double t0, double t1, float v)
    {
        if (!Scatter) {
            composite<Emit>(res, ctx.m, double(v) * (t1 - t0));
            return maxOf(res.T) >= ctx.threshold;
        }
        if (cachedOnly) {
            // A constant piece inside one dual cell (a constant cell of a leaf) takes the cell's rule.
            const glm::dvec3 pm = r.o + 0.5 * (t0 + t1) * r.d;
            const Coord ijk{int32_t(std::floor(pm.x)), int32_t(std::floor(pm.y)), int32_t(std::floor(pm.z))};
            const glm::dvec3 lo(ijk.x, ijk.y, ijk.z), p0 = r.o + t0 * r.d - lo, p1 = r.o + t1 * r.d - lo;
            const double eps = 1e-9;
            if (glm::all(glm::greaterThanEqual(glm::min(p0, p1), glm::dvec3(-eps))) &&
                glm::all(glm::lessThanEqual(glm::max(p0, p1), glm::dvec3(1.0 + eps)))) {
                const float c[8] = {v, v, v, v, v, v, v, v};
                if (cachedCell(t0, t1, ijk, c)) return maxOf(res.T) >= ctx.threshold;
            }
        }
        return scatterSegment(t0, t1, [&](double a, double b) { return double(v) * (b - a); });
    }
    bool cell(double t0, double t1, const Coord& ijk, const float* c)
    {
        if (!Scatter) {
            composite<Emit>(res, ctx.m, cellIntegral(r, t0, t1, ijk, c));
            return maxOf(res.T) >= ctx.threshold;
        }
        if (cachedOnly && cachedCell(t0, t1, ijk, c)) return maxOf(res.T) >= ctx.threshold;
        return scatterSegment(t0, t1, [&](double a, double b) { return cellIntegral(r, a, b, ijk, c); });
    }

    // One dual cell crossing whose every light comes from a transmittance cache. The in-scattering is
    //     integral sigma_t rho(t) exp(-sigma_t (I(t) + D(t))) dt  times albedo * phase * radiance,
    // I the camera's density integral from t0 (the cubic's own integral, exact) and D the light's: at each
    // point, the cache's D bilinear on the cell face where the point's light ray leaves the cell, plus that
    // piece's exact integral (exitDepth: exact along the light inside the cell, interpolated only across
    // it). The integrand is smooth; Gauss-Legendre with 4 nodes on pieces of at most three units of
    // optical depth (of I and D's range together) integrates it to about 4e-6 relative (the rule's
    // remainder, f^(8) / 1.8e9 on [0, 1], of an integrand whose exponent moves by at most 3 per piece:
    // 3^8 / 1.8e9), for 1.3 nodes per unit of depth where 3 nodes per unit would give 5e-7. False where a
    // light's cache has no leaf at ijk (the caller takes the general path).
    // D at local point x of the cell from its light ray's exit: the exit face's bilinear D plus the exact
    // density integral from x to the exit.
    double exitDepth(size_t k, const float* dc, const float* c, const glm::dvec3& x) const
    {
        const glm::dvec3& l = (*lights)[k].cellLight;
        double te = std::numeric_limits<double>::infinity();
        int axis = 0;
        for (int a = 0; a < 3; ++a) {
            if (l[a] == 0.0) continue;
            const double ta = ((l[a] > 0.0 ? 1.0 : 0.0) - x[a]) / l[a];
            if (ta < te) {
                te = ta;
                axis = a;
            }
        }
        te = std::max(0.0, te);
        glm::dvec3 e = glm::clamp(x + te * l, 0.0, 1.0);
        e[axis] = l[axis] > 0.0 ? 1.0 : 0.0;
        const double face = lerp3(dc, e);
        const double f0 = lerp3(c, x), fm = lerp3(c, x + 0.5 * te * l), f1 = lerp3(c, e);
        return face + te * (f0 + 4.0 * fm + f1) / 6.0;
    }

    bool cachedCell(double t0, double t1, const Coord& ijk, const float* c)
    {
        constexpr int kMaxLights = 8;
        const size_t nl = ctx.lights.size();
        if (nl > kMaxLights) return false;
        float dc[kMaxLights][8];
        for (size_t k = 0; k < nl; ++k)
            if (!ctx.lights[k].cache->dualCellCorners(ijk, dc[k])) return false;
        const glm::dvec3 base = r.o - glm::dvec3(ijk.x, ijk.y, ijk.z);
        const CellCubic rho(c, base, r.d, t0, t1);
        // I(u) = integral_0^u rho, from the cubic's Newton form.
        auto I = [&](double u) {
            const double h = rho.h, u2 = u * u;
            return rho.f0 * u + rho.d1 * 0.5 * u2 + rho.d2 * (u2 * u / 3.0 - 0.5 * h * u2) +
                   rho.d3 * (0.25 * u2 * u2 - h * u2 * u + h * h * u2);
        };
        const double len = t1 - t0, total = I(len);
        const double sMax = maxOf(ctx.m.sigmaT);
        double span = total;
        for (size_t k = 0; k < nl; ++k) {
            float lo = dc[k][0], hi = dc[k][0];
            for (int q = 1; q < 8; ++q) {
                lo = std::min(lo, dc[k][q]);
                hi = std::max(hi, dc[k][q]);
            }
            span = std::max(span, total + double(hi - lo));
        }
        const int pieces = int(std::min(64.0, std::max(1.0, std::ceil(sMax * span / 3.0))));
        // Gauss-Legendre's 4 nodes and weights on [0, 1]; a thin cell (exponent moving by at most 0.3)
        // takes the 2-node rule, whose remainder f^(4) / 4320 is then below 2e-6 relative.
        static constexpr double kNode4[4] = {0.5 - 0.4305681557970262, 0.5 - 0.1699905217924281, 0.5 + 0.1699905217924281,
                                             0.5 + 0.4305681557970262};
        static constexpr double kWeight4[4] = {0.1739274225687269, 0.3260725774312731, 0.3260725774312731, 0.1739274225687269};
        static constexpr double kNode2[2] = {0.5 - 0.2886751345948129, 0.5 + 0.2886751345948129};
        static constexpr double kWeight2[2] = {0.5, 0.5};
        const bool thin = sMax * span <= 0.3;
        const int nodes = thin ? 2 : 4;
        const double* node = thin ? kNode2 : kNode4;
        const double* weight = thin ? kWeight2 : kWeight4;
        const double hp = len / pieces;
        glm::dvec3 L(0.0);
        const bool grey = ctx.m.sigmaT.x == ctx.m.sigmaT.y && ctx.m.sigmaT.x == ctx.m.sigmaT.z;
        for (int p = 0; p < pieces; ++p)
            for (int q = 0; q < nodes; ++q) {
                const double u = (p + node[q]) * hp;
                const double w = weight[q] * hp * rho.at(u), Iu = I(u);
                for (size_t k = 0; k < nl; ++k) {
                    const double depth = Iu + exitDepth(k, dc[k], c, base + (t0 + u) * r.d);
                    const glm::dvec3 tr = grey ? glm::dvec3(std::exp(-ctx.m.sigmaT.x * depth)) : glm::exp(-ctx.m.sigmaT * depth);
                    L += w * ctx.m.sigmaT * tr * (*lights)[k].factor;
                }
            }
        counters.cacheLookups += uint64_t(nodes * pieces) * nl;
        res.L += res.T * L;
        composite<Emit>(res, ctx.m, total);
        return true;
    }

    // The source of light `k` at t: albedo * phase * radiance * transmittance to the light, per unit
    // extinction (see inscatter.h). A shadow ray that would run inside a cell face (a light parallel to the
    // face, from a point on it) belongs to one side by the traversal's half-open rule, which need not be the
    // side of the piece being integrated: there the point moves by `side` (a millionth of a cell) into it.
    glm::dvec3 source(size_t k, double t, double side, bool* onFace = nullptr)
    {
        ++counters.inscatter;
        const Light& l = ctx.lights[k];
        const LightOnRay& lr = (*lights)[k];
        glm::dvec3 x = o + t * d;
        glm::dvec3 toLight = lr.toLight, factor = lr.factor;
        double dist = std::numeric_limits<double>::infinity();
        if (l.type != Light::Type::Directional) {
            glm::dvec3 radiance;
            if (!lightGeometry(l, x, toLight, dist, radiance)) return glm::dvec3(0.0);
            factor = albedo * hgPhase(glm::dot(-toLight, -d), ctx.m.g) * radiance;
        }
        glm::dvec3 cellPoint = r.o + t * r.d;
        if ((l.type != Light::Type::Directional || lr.mayGraze) && grazesFace(cellPoint, glm::dmat3(ctx.vol->indexFromWorld) * toLight)) {
            if (onFace) *onFace = true;
            t += side;
            x = o + t * d;
            cellPoint = r.o + t * r.d;
        }
        if (!(factor.x > 0.0 || factor.y > 0.0 || factor.z > 0.0)) return glm::dvec3(0.0);
        glm::dvec3 indexPoint = ctx.filter == Filter::Nearest ? cellPoint - 0.5 : cellPoint;
        glm::dvec3 f = factor * lightTransmittance(ctx, l, x, indexPoint, toLight, dist, counters);
        if constexpr (Colored) {
            ++counters.colorLookups;
            f *= ctx.color->at(x, ctx.filter);
        }
        return f;
    }

    // One segment whose exact density integral over any [a, b] inside it is integral(a, b), cut into pieces
    // of at most one cell; each piece's in-scattering per light by inscatterPiece, its emission and
    // transmittance in closed form.
    template <class Integral>
    bool scatterSegment(double t0, double t1, Integral&& integral)
    {
        auto depth = [&](double a, double b) { return ctx.m.sigmaT * integral(a, b); };
        const int n = int(std::min(1e6, std::max(1.0, std::ceil((t1 - t0) * cellsPerT))));
        const double h = (t1 - t0) / n;
        const double nudge = 1e-6 / cellsPerT;
        const InscatterSettings kOnce{std::numeric_limits<double>::infinity(), 0};
        for (int i = 0; i < n; ++i) {
            const double a = t0 + i * h, b = i + 1 == n ? t1 : t0 + (i + 1) * h;
            const double I = integral(a, b);
            if (I > 0.0) {
                const glm::dvec3 A = ctx.m.sigmaT * I;
                for (size_t k = 0; k < ctx.lights.size(); ++k) {
                    auto src = [&](double t) { return source(k, t, nudge); };
                    LightOnRay& lr = (*lights)[k];
                    SourceSample& sa = lr.last;
                    if (sa.t != a) sa = {a, src(a)};
                    bool onFace = false;
                    SourceSample sb{b, source(k, b, -nudge, &onFace)};
                    // A source from exact shadow rays or the cache is smooth inside a cell and refined; a
                    // marched shadow's jitter makes it noisy, which halving would chase for nothing: its
                    // piece takes the parabola through its ends and middle, once.
                    res.L += res.T * inscatterPiece(sa, sb, A, src, depth, lr.exact ? ctx.inscatter : kOnce, 0, counters.inscatterLimited);
                    sa = onFace ? SourceSample{std::numeric_limits<double>::quiet_NaN(), glm::dvec3(0.0)} : sb;
                }
            }
            composite<Emit>(res, ctx.m, I);
            if (maxOf(res.T) < ctx.threshold) return false;
        }
        return true;
    }
};

template <bool Emit, bool Scatter, bool Colored>
RayResult exactKernel(const RayContext& ctx, const glm::dvec3& o, const glm::dvec3& d, double tmin, double tmax,
                      WalkCounters& counters)
{
    CellRay r = toCellRay(*ctx.vol, ctx.filter, o, d);
    bool tri = ctx.filter == Filter::Trilinear;
    // Per-thread scratch, no allocation per ray: per light, what is fixed along the ray.
    thread_local std::vector<LightOnRay> lights;
    const glm::dvec3& st = ctx.m.sigmaT;
    const glm::dvec3 albedo(st.x > 0 ? ctx.m.sigmaS.x / st.x : 0.0, st.y > 0 ? ctx.m.sigmaS.y / st.y : 0.0,
                            st.z > 0 ? ctx.m.sigmaS.z / st.z : 0.0);
    if (Scatter) {
        lights.resize(ctx.lights.size());
        for (size_t k = 0; k < ctx.lights.size(); ++k) {
            const Light& l = ctx.lights[k];
            LightOnRay& lr = lights[k];
            lr.last = SourceSample{std::numeric_limits<double>::quiet_NaN(), glm::dvec3(0.0)};
            lr.exact = l.cache || ctx.shadowStep <= 0.0;  // a cached shadow depth is smooth inside a cell
            lr.toLight = -l.direction;
            lr.factor = l.type == Light::Type::Directional ? albedo * hgPhase(glm::dot(l.direction, -d), ctx.m.g) * l.radiance
                                                          : glm::dvec3(0.0);
            glm::dvec3 c = glm::dmat3(ctx.vol->indexFromWorld) * lr.toLight;
            lr.mayGraze = c.x == 0.0 || c.y == 0.0 || c.z == 0.0;
            lr.cellLight = c;
        }
    }
    // (Cells whose light a mesh may block take the general path, whose lookups ask the meshes point by
    // point: their cache says so, ShadowCache::dualCellCorners.)
    bool cachedOnly = Scatter && !Colored && ctx.filter == Filter::Trilinear && !ctx.lights.empty();
    for (const Light& l : ctx.lights) cachedOnly = cachedOnly && l.cache && l.type == Light::Type::Directional;
    ExactVisitor<Emit, Scatter, Colored> vis{ctx, r, o, d, glm::length(r.d), counters, &lights, albedo, {}, cachedOnly};
    TreeWalker<ExactVisitor<Emit, Scatter, Colored>> walker(ctx.vol->tree, tri, vis, counters);
    walker.walk(r, tmin, tmax);
    return vis.res;
}

// The density integral along a ray, exact, stopping once it passes stopAt (a shadow ray: every channel's
// transmittance below the threshold; infinity for the whole integral).
struct IntegralVisitor {
    const CellRay& r;
    double stopAt = std::numeric_limits<double>::infinity();
    double sum = 0.0;
    bool constant(double t0, double t1, float v)
    {
        sum += double(v) * (t1 - t0);
        return sum < stopAt;
    }
    bool cell(double t0, double t1, const Coord& ijk, const float* c)
    {
        sum += cellIntegral(r, t0, t1, ijk, c);
        return sum < stopAt;
    }
};

// The density at cell-space point q inside a leaf's slot, from the leaf's own 9^3 values: the dual cell
// holding q (trilinear) or the voxel (nearest; its cell space is index + 0.5).
inline double leafDensity(const LeafNode& leaf, bool trilinear, const glm::dvec3& q)
{
    const glm::dvec3 local = q - glm::dvec3(leaf.origin.x, leaf.origin.y, leaf.origin.z);
    const int x = std::clamp(int(std::floor(local.x)), 0, 7), y = std::clamp(int(std::floor(local.y)), 0, 7),
              z = std::clamp(int(std::floor(local.z)), 0, 7);
    if (!trilinear) return leaf.at(x, y, z);
    float c[8];
    for (int k = 0; k < 8; ++k) c[k] = leaf.at(x + (k >> 2), y + ((k >> 1) & 1), z + (k & 1));
    return lerp3(c, local - glm::dvec3(x, y, z));
}

// The fixed-step march: samples at t = tOrigin + (k + jitter) h, each standing for a step of length h, taken
// inside the segments the traversal hands out, which is the same as marching the whole ray (a sample
// anywhere else has density 0) without paying for empty space. Leaves are sampled from their own values
// without a cell walk. What the samples make is the accumulator's: a camera ray's composite, or a shadow
// ray's density integral (which takes constant ranges, tiles and constant nodes, whole and exactly, as the
// exact walk takes them).
template <class Acc>
struct MarchVisitor {
    const CellRay& r;
    double h, jitter, tOrigin;
    bool trilinear;
    Acc acc;
    WalkCounters& counters;

    template <class Density>
    bool run(double t0, double t1, Density&& rho)
    {
        return forEachStep(t0, t1, tOrigin, h, jitter, [&](double t) {
            ++counters.samples;
            return acc.step(rho(t) * h);
        });
    }
    bool constant(double t0, double t1, float v)
    {
        if constexpr (Acc::kWholeRuns) return acc.run(double(v) * (t1 - t0));
        else return run(t0, t1, [&](double) { return double(v); });
    }
    // Dual cells of a tile's faces, which reach into the neighbours (leaves come whole, to leafSlot).
    bool cell(double t0, double t1, const Coord& ijk, const float* c)
    {
        const glm::dvec3 base = r.o - glm::dvec3(ijk.x, ijk.y, ijk.z);
        return run(t0, t1, [&](double t) { return lerp3(c, base + t * r.d); });
    }
    bool leafSlot(double t0, double t1, const LeafNode& leaf)
    {
        return run(t0, t1, [&](double t) { return leafDensity(leaf, trilinear, r.o + t * r.d); });
    }
};

// A camera ray's emission-absorption composite, front to back, until the threshold.
struct MarchComposite {
    static constexpr bool kWholeRuns = false;
    const MediumCoeffs& m;
    double threshold;
    RayResult res;
    bool step(double rhoH)
    {
        composite<true>(res, m, rhoH);
        return !(maxOf(res.T) < threshold);
    }
};

// A shadow ray's density integral, until it passes stopAt.
struct MarchIntegral {
    static constexpr bool kWholeRuns = true;
    double stopAt;
    double sum = 0.0;
    bool step(double rhoH)
    {
        sum += rhoH;
        return !(sum >= stopAt);
    }
    bool run(double integral)
    {
        sum += integral;
        return sum < stopAt;
    }
};

} // namespace

CellRay toCellRay(const Volume& vol, Filter filter, const glm::dvec3& o, const glm::dvec3& d)
{
    CellRay r;
    double shift = filter == Filter::Nearest ? 0.5 : 0.0;
    r.o = glm::dvec3(vol.indexFromWorld * glm::dvec4(o, 1.0)) + shift;
    r.d = glm::dvec3(vol.indexFromWorld * glm::dvec4(d, 0.0));
    return r;
}

double shadowJitter(const glm::dvec3& o)
{
    uint64_t h = 0x9e3779b97f4a7c15ull;
    for (int k = 0; k < 3; ++k) {
        uint64_t bits;
        std::memcpy(&bits, &o[k], sizeof bits);
        h ^= bits + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2);
        h *= 0xbf58476d1ce4e5b9ull;
        h ^= h >> 31;
    }
    return double(h >> 11) * 0x1.0p-53;
}

bool lightGeometry(const Light& l, const glm::dvec3& x, glm::dvec3& toLight, double& dist, glm::dvec3& radiance)
{
    radiance = l.radiance;
    if (l.type == Light::Type::Directional) {
        toLight = -l.direction;
        dist = std::numeric_limits<double>::infinity();
        return true;
    }
    glm::dvec3 v = l.position - x;
    dist = glm::length(v);
    if (!(dist > 0.0)) return false;
    toLight = v / dist;
    radiance /= dist * dist;
    return true;
}

glm::dvec3 lightTransmittance(const RayContext& ctx, const Light& l, const glm::dvec3& x, const glm::dvec3& indexPoint,
                              const glm::dvec3& toLight, double dist, WalkCounters& counters)
{
    if (ctx.occluders && ctx.occluders->occluded(x, toLight, ctx.occluders->epsilon, dist)) return glm::dvec3(0.0);
    if (l.cache) {
        double D = l.cache->densityIntegral(indexPoint);
        if (D >= 0.0) {
            ++counters.cacheLookups;
            return glm::exp(-ctx.m.sigmaT * D);
        }
    }
    ++counters.shadowRays;
    return transmittance(ctx, x, toLight, dist, counters);
}

ExactKernel chooseExactKernel(bool emission, bool scattering, bool colored)
{
    if (scattering && colored) return emission ? &exactKernel<true, true, true> : &exactKernel<false, true, true>;
    if (scattering) return emission ? &exactKernel<true, true, false> : &exactKernel<false, true, false>;
    return emission ? &exactKernel<true, false, false> : &exactKernel<false, false, false>;
}

RayContext layerContext(const Layer& layer, Filter filter, double threshold)
{
    RayContext ctx;
    ctx.vol = layer.vol;
    ctx.medium = layer.medium;
    ctx.color = layer.medium->color();
    ctx.filter = filter;
    ctx.threshold = threshold;
    ctx.proportional = layer.medium->proportional(ctx.m);
    ctx.knots = layer.medium->knots();
    ctx.shaded = layer.shaded;
    ctx.gradientOpacity = layer.gradientOpacity.get();
    ctx.isosurfaces = layer.isosurfaces.get();
    if (ctx.isosurfaces)
        for (const IsoSurface& s : *ctx.isosurfaces) ctx.isoValues.push_back(s.value);
    if (!ctx.proportional) ctx.m = MediumCoeffs{glm::dvec3(0.0), glm::dvec3(0.0), glm::dvec3(0.0), 0.0};
    return ctx;
}

glm::dvec3 transmittance(const RayContext& ctx, const glm::dvec3& o, const glm::dvec3& d, double tmax,
                         WalkCounters& counters)
{
    if (!ctx.proportional && ctx.medium) return shapedTransmittance(ctx, o, d, tmax, counters);
    return glm::exp(-ctx.m.sigmaT * shadowDensityIntegral(ctx, o, d, tmax, counters));
}

double shadowDensityIntegral(const RayContext& ctx, const glm::dvec3& o, const glm::dvec3& d, double tmax,
                             WalkCounters& counters)
{
    CellRay r = toCellRay(*ctx.vol, ctx.filter, o, d);
    double sigmaMin = std::min(ctx.m.sigmaT.x, std::min(ctx.m.sigmaT.y, ctx.m.sigmaT.z));
    double stopAt = ctx.threshold > 0.0 && sigmaMin > 0.0 ? -std::log(ctx.threshold) / sigmaMin
                                                            : std::numeric_limits<double>::infinity();
    if (ctx.shadowStep > 0.0) {
        MarchVisitor<MarchIntegral> vis{r, ctx.shadowStep / glm::length(r.d), shadowJitter(o), 0.0, ctx.filter == Filter::Trilinear,
                                        {stopAt}, counters};
        TreeWalker<MarchVisitor<MarchIntegral>> walker(ctx.vol->tree, ctx.filter == Filter::Trilinear, vis, counters);
        walker.walk(r, 0.0, tmax);
        return std::min(vis.acc.sum, stopAt);
    }
    IntegralVisitor vis{r, stopAt};
    TreeWalker<IntegralVisitor> walker(ctx.vol->tree, ctx.filter == Filter::Trilinear, vis, counters);
    walker.walk(r, 0.0, tmax);
    return std::min(vis.sum, stopAt);
}

RayResult integrateExact(const Volume& vol, Filter filter, const MediumCoeffs& m, const glm::dvec3& o,
                         const glm::dvec3& d, double tmin, double tmax, double threshold, WalkCounters& counters)
{
    RayContext ctx;
    ctx.vol = &vol;
    ctx.filter = filter;
    ctx.m = m;
    ctx.threshold = threshold;
    bool emission = m.emission.x > 0 || m.emission.y > 0 || m.emission.z > 0;
    return chooseExactKernel(emission, false)(ctx, o, d, tmin, tmax, counters);
}

double densityAtCell(const DensityTree& tree, Filter filter, const glm::dvec3& q)
{
    Coord i{int32_t(std::floor(q.x)), int32_t(std::floor(q.y)), int32_t(std::floor(q.z))};
    const LeafNode* leaf = tree.leafAt(i);
    if (filter == Filter::Nearest) return leaf ? leaf->at(i.x & 7, i.y & 7, i.z & 7) : tree.valueAt(i);
    float c[8];
    for (int k = 0; k < 8; ++k) {
        int dx = k >> 2, dy = (k >> 1) & 1, dz = k & 1;
        c[k] = leaf ? leaf->at((i.x & 7) + dx, (i.y & 7) + dy, (i.z & 7) + dz) : tree.valueAt({i.x + dx, i.y + dy, i.z + dz});
    }
    return lerp3(c, q - glm::dvec3(i.x, i.y, i.z));
}

double densityIntegral(const Volume& vol, Filter filter, const glm::dvec3& o, const glm::dvec3& d, double tmin,
                       double tmax, WalkCounters* counters)
{
    CellRay r = toCellRay(vol, filter, o, d);
    bool tri = filter == Filter::Trilinear;
    IntegralVisitor vis{r};
    WalkCounters local;
    TreeWalker<IntegralVisitor> walker(vol.tree, tri, vis, counters ? *counters : local);
    walker.walk(r, tmin, tmax);
    return vis.sum;
}

RayResult integrateMarch(const Volume& vol, Filter filter, const MediumCoeffs& m, const glm::dvec3& o,
                         const glm::dvec3& d, double tmin, double tmax, double threshold, double stepVoxels,
                         double jitter, WalkCounters& counters)
{
    CellRay r = toCellRay(vol, filter, o, d);
    bool tri = filter == Filter::Trilinear;
    MarchVisitor<MarchComposite> vis{r, stepVoxels / glm::length(r.d), jitter, tmin, tri, {m, threshold, {}}, counters};
    TreeWalker<MarchVisitor<MarchComposite>> walker(vol.tree, tri, vis, counters);
    walker.walk(r, tmin, tmax);
    return vis.acc.res;
}

} // namespace brume
