#include "brume/render/pathtrace.h"
#include "brume/render/layered.h"
#include "brume/render/phase.h"

#include <cmath>
#include <limits>

namespace brume {

Rng::Rng(uint64_t seed, uint64_t stream) : mState(0), mInc((stream << 1u) | 1u)
{
    next();
    mState += seed;
    next();
}

uint32_t Rng::next()
{
    uint64_t old = mState;
    mState = old * 6364136223846793005ull + mInc;
    uint32_t xorshifted = uint32_t(((old >> 18u) ^ old) >> 27u);
    uint32_t rot = uint32_t(old >> 59u);
    return (xorshifted >> rot) | (xorshifted << ((32u - rot) & 31u));
}

double Rng::uniform() { return double(next()) * 0x1.0p-32; }

namespace {

const double kInf = std::numeric_limits<double>::infinity();

// Exponential free path with the given rate (> 0).
inline double freePath(Rng& rng, double rate) { return -std::log1p(-rng.uniform()) / rate; }

double pick(const glm::dvec3& v, int channel) { return channel < 0 ? v.x : v[channel]; }

// Majorants come from the provider's bound over each node's values, never from one global maximum.
struct DeltaVisitor {
    const RayContext& ctx;
    const CellRay& r;
    int channel;
    Rng& rng;
    WalkCounters& counters;
    double tHit = -1.0, value = 0.0;

    bool constant(double t0, double t1, float v)
    {
        // A constant region needs no null collisions: the free path is exactly exponential.
        double rate = pick(extinctionAt(ctx, v), channel);
        if (rate <= 0.0) return true;
        double t = t0 + freePath(rng, rate);
        if (t < t1) { tHit = t; value = v; return false; }
        return true;
    }
    bool majorant(double t0, double t1, float maxDensity)
    {
        double rate = pick(maxExtinctionAt(ctx, maxDensity), channel);
        if (rate <= 0.0) return true;
        for (double t = t0 + freePath(rng, rate); t < t1; t += freePath(rng, rate)) {
            ++counters.samples;
            double rho = densityAtCell(ctx.vol->tree, ctx.filter, r.o + t * r.d);
            if (rng.uniform() * rate < pick(extinctionAt(ctx, rho), channel)) { tHit = t; value = rho; return false; }
        }
        return true;
    }
    bool cell(double, double, const Coord&, const float*) { return true; }  // not called by a coarse walk
};

struct RatioVisitor {
    const RayContext& ctx;
    const CellRay& r;
    Rng& rng;
    WalkCounters& counters;
    glm::dvec3 T{1.0};

    bool constant(double t0, double t1, float v)
    {
        T *= glm::exp(-extinctionAt(ctx, v) * (t1 - t0));  // exact where the density is constant
        return T.x + T.y + T.z > 0.0;
    }
    bool majorant(double t0, double t1, float maxDensity)
    {
        const glm::dvec3 bound = maxExtinctionAt(ctx, maxDensity);
        double rate = std::max(bound.x, std::max(bound.y, bound.z));
        if (rate <= 0.0) return true;
        for (double t = t0 + freePath(rng, rate); t < t1; t += freePath(rng, rate)) {
            ++counters.samples;
            double rho = densityAtCell(ctx.vol->tree, ctx.filter, r.o + t * r.d);
            T *= glm::dvec3(1.0) - extinctionAt(ctx, rho) / rate;
        }
        return true;
    }
    bool cell(double, double, const Coord&, const float*) { return true; }
};

} // namespace

// Delta tracking against one majorant for the whole grid, the textbook form: the grid's largest value over
// its whole box, empty space included (the ablation the tree's majorants are measured against).
static bool deltaTrackGlobal(const RayContext& ctx, int channel, const CellRay& r, double tmax, Rng& rng, double& t, double& value,
                      WalkCounters& counters)
{
    const DensityTree& tree = ctx.vol->tree;
    if (!tree.hasDensity()) return false;
    const double rate = pick(maxExtinctionAt(ctx, double(tree.valueRange().hi)), channel);
    if (!(rate > 0.0)) return false;
    const int reach = ctx.filter == Filter::Trilinear ? 1 : 0;
    const glm::dvec3 lo(tree.densityMin.x, tree.densityMin.y, tree.densityMin.z);
    // Density is nonzero on (min - 1, max + 1) in a trilinear cell space, [min, max + 1) in a nearest one.
    const glm::dvec3 hi(tree.densityMax.x + 1, tree.densityMax.y + 1, tree.densityMax.z + 1);
    double ta = 0.0, tb = tmax;
    if (!clipToBox(r, lo - double(reach), hi, ta, tb)) return false;
    for (double s = ta + freePath(rng, rate); s < tb; s += freePath(rng, rate)) {
        ++counters.samples;
        const double rho = densityAtCell(tree, ctx.filter, r.o + s * r.d);
        if (rng.uniform() * rate < pick(extinctionAt(ctx, rho), channel)) {
            t = s;
            value = rho;
            return true;
        }
    }
    return false;
}

bool deltaTrack(const RayContext& ctx, int channel, const glm::dvec3& o, const glm::dvec3& d, double tmax, Rng& rng,
                double& t, double& value, WalkCounters& counters)
{
    CellRay r = toCellRay(*ctx.vol, ctx.filter, o, d);
    if (ctx.globalMajorant) return deltaTrackGlobal(ctx, channel, r, tmax, rng, t, value, counters);
    DeltaVisitor vis{ctx, r, channel, rng, counters};
    TreeWalker<DeltaVisitor, true> walker(ctx.vol->tree, ctx.filter == Filter::Trilinear, vis, counters);
    walker.walk(r, 0.0, tmax);
    t = vis.tHit;
    value = vis.value;
    return vis.tHit >= 0.0;
}

glm::dvec3 ratioTracking(const RayContext& ctx, const glm::dvec3& o, const glm::dvec3& d, double tmax, Rng& rng,
                         WalkCounters& counters)
{
    CellRay r = toCellRay(*ctx.vol, ctx.filter, o, d);
    RatioVisitor vis{ctx, r, rng, counters};
    TreeWalker<RatioVisitor, true> walker(ctx.vol->tree, ctx.filter == Filter::Trilinear, vis, counters);
    walker.walk(r, 0.0, tmax);
    return vis.T;
}

glm::dvec3 walkRadiance(const LayeredContext& lc, const WalkSettings& ws, const glm::dvec3& o, const glm::dvec3& d, Rng& rng,
                        WalkCounters& counters, glm::dvec3* direct)
{
    const bool env = ws.environment.x > 0 || ws.environment.y > 0 || ws.environment.z > 0;
    glm::dvec3 L(0.0), x = o, w = d;
    glm::dvec3 beta(1.0), L0(0.0);
    bool lastDelta = false;
    for (int bounce = 0; bounce < ws.bounces; ++bounce) {
        // The first collision in a sum of independent media is the nearest of each medium's first collision.
        double t = kInf, value = 0.0;
        const RayContext* hit = nullptr;
        for (const RayContext& c : lc.layers) {
            double tv, vv;
            if (c.medium->absorbs() && deltaTrack(c, ws.channel, x, w, t, rng, tv, vv, counters) && tv < t) {
                t = tv;
                value = vv;
                hit = &c;
            }
        }
        if (!hit) {
            // With |g| = 1 the phase function is a delta that next-event estimation cannot hit: light reaches
            // such a path only when it escapes, where the environment is counted instead.
            if (lastDelta) L += beta * ws.environment;
            break;
        }
        const Medium& med = *hit->medium;
        x += t * w;
        ++counters.inscatter;
        // The albedo at the collision (a colour grid is read there, once per scattering event).
        beta *= med.scattering(value, x, hit->filter, counters) / pick(med.extinction(value), ws.channel);
        const double g = med.g();
        lastDelta = std::abs(g) >= 1.0;
        if (lastDelta) {
            w = g > 0 ? w : -w;
            continue;
        }
        // Next-event estimation: light travels along -toLight, scatters into -w.
        for (size_t k = 0; k < lc.lights.size(); ++k) {
            glm::dvec3 toLight, radiance;
            double dist;
            if (!lightGeometry(lc.lights[k], x, toLight, dist, radiance)) continue;
            double phase = hgPhase(glm::dot(toLight, w), g);
            if (phase <= 0.0) continue;
            L += beta * phase * radiance * transmittanceToLight(lc, k, x, toLight, dist, counters);
        }
        if (env) {
            // The environment is constant, so sampling its direction from the phase function makes the
            // estimate environment * transmittance (phase / pdf = 1).
            glm::dvec3 wl = directionAround(w, hgSampleCos(g, rng.uniform()), rng.uniform());
            glm::dvec3 T(1.0);
            for (const RayContext& c : lc.layers) {
                if (!c.medium->absorbs()) continue;
                ++counters.shadowRays;
                T *= transmittance(c, x, wl, kInf, counters);
            }
            L += beta * ws.environment * T;
        }
        if (bounce == 0) L0 = L;
        // Continue: the new direction from the phase function around the current one.
        w = directionAround(w, hgSampleCos(g, rng.uniform()), rng.uniform());
        if (bounce >= 3) {  // Russian roulette on a path that carries little
            double q = std::min(1.0, std::max(beta.x, std::max(beta.y, beta.z)) * 4.0);
            if (rng.uniform() >= q) break;
            beta /= q;
        }
    }
    auto carried = [&](const glm::dvec3& v) {
        if (ws.channel < 0) return v;
        glm::dvec3 one(0.0);
        one[ws.channel] = 3.0 * v[ws.channel];  // a path carries one channel chosen with probability 1/3
        return one;
    };
    if (direct) *direct = carried(L0);
    return carried(L);
}

} // namespace brume
