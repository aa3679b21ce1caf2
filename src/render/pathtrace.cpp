#include "brume/render/pathtrace.h"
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

struct DeltaVisitor {
    const RayContext& ctx;
    const CellRay& r;
    double sigmaT;
    Rng& rng;
    WalkCounters& counters;
    double tHit = -1.0;

    bool constant(double t0, double t1, float v)
    {
        // A constant region needs no null collisions: the free path is exactly exponential.
        double rate = sigmaT * double(v);
        if (rate <= 0.0) return true;
        double t = t0 + freePath(rng, rate);
        if (t < t1) { tHit = t; return false; }
        return true;
    }
    bool majorant(double t0, double t1, float maxDensity)
    {
        double rate = sigmaT * double(maxDensity);
        if (rate <= 0.0) return true;
        for (double t = t0 + freePath(rng, rate); t < t1; t += freePath(rng, rate)) {
            ++counters.samples;
            double rho = densityAtCell(ctx.vol->tree, ctx.filter, r.o + t * r.d);
            if (rng.uniform() * double(maxDensity) < rho) { tHit = t; return false; }
        }
        return true;
    }
    bool cell(double, double, const Coord&, const float*) { return true; }  // not called by a coarse walk
};

struct RatioVisitor {
    const RayContext& ctx;
    const CellRay& r;
    double sigmaMax;  // largest channel of sigma_t
    Rng& rng;
    WalkCounters& counters;
    glm::dvec3 T{1.0};

    bool constant(double t0, double t1, float v)
    {
        T *= glm::exp(-ctx.m.sigmaT * (double(v) * (t1 - t0)));  // exact where the density is constant
        return T.x + T.y + T.z > 0.0;
    }
    bool majorant(double t0, double t1, float maxDensity)
    {
        double rate = sigmaMax * double(maxDensity);
        if (rate <= 0.0) return true;
        for (double t = t0 + freePath(rng, rate); t < t1; t += freePath(rng, rate)) {
            ++counters.samples;
            double rho = densityAtCell(ctx.vol->tree, ctx.filter, r.o + t * r.d);
            T *= glm::dvec3(1.0) - ctx.m.sigmaT * rho / rate;
        }
        return true;
    }
    bool cell(double, double, const Coord&, const float*) { return true; }
};

double pick(const glm::dvec3& v, int channel) { return channel < 0 ? v.x : v[channel]; }

} // namespace

bool deltaTrack(const RayContext& ctx, double sigmaT, const glm::dvec3& o, const glm::dvec3& d, double tmax, Rng& rng,
                double& t, WalkCounters& counters)
{
    CellRay r = toCellRay(*ctx.vol, ctx.filter, o, d);
    DeltaVisitor vis{ctx, r, sigmaT, rng, counters};
    TreeWalker<DeltaVisitor, true> walker(ctx.vol->tree, ctx.filter == Filter::Trilinear, vis, counters);
    walker.walk(r, 0.0, tmax);
    t = vis.tHit;
    return vis.tHit >= 0.0;
}

glm::dvec3 ratioTracking(const RayContext& ctx, const glm::dvec3& o, const glm::dvec3& d, double tmax, Rng& rng,
                         WalkCounters& counters)
{
    CellRay r = toCellRay(*ctx.vol, ctx.filter, o, d);
    double sigmaMax = std::max(ctx.m.sigmaT.x, std::max(ctx.m.sigmaT.y, ctx.m.sigmaT.z));
    RatioVisitor vis{ctx, r, sigmaMax, rng, counters};
    TreeWalker<RatioVisitor, true> walker(ctx.vol->tree, ctx.filter == Filter::Trilinear, vis, counters);
    walker.walk(r, 0.0, tmax);
    return vis.T;
}

glm::dvec3 walkRadiance(const RayContext& ctx, const WalkSettings& ws, const glm::dvec3& o, const glm::dvec3& d,
                        Rng& rng, WalkCounters& counters)
{
    const RayContext* one = &ctx;
    return walkRadiance(&one, 1, ws, o, d, rng, counters);
}

glm::dvec3 walkRadiance(const RayContext* const* layers, size_t count, const WalkSettings& ws, const glm::dvec3& o,
                        const glm::dvec3& d, Rng& rng, WalkCounters& counters)
{
    const bool env = ws.environment.x > 0 || ws.environment.y > 0 || ws.environment.z > 0;
    // Light reaching x along toLight through every layer: the cache where there is one layer with one.
    auto toLightThroughAll = [&](const Light& l, const glm::dvec3& x, const glm::dvec3& toLight, double dist) {
        if (count == 1)
            return lightTransmittance(*layers[0], l, x, glm::dvec3(layers[0]->vol->indexFromWorld * glm::dvec4(x, 1.0)),
                                      toLight, dist, counters);
        glm::dvec3 T(1.0);
        for (size_t v = 0; v < count; ++v) {
            ++counters.shadowRays;
            T *= transmittance(*layers[v], x, toLight, dist, counters);
        }
        return T;
    };
    glm::dvec3 L(0.0), x = o, w = d;
    glm::dvec3 beta(1.0);
    bool lastDelta = false;
    for (int bounce = 0; bounce < ws.bounces; ++bounce) {
        // The first collision in a sum of independent media is the nearest of each medium's first collision.
        double t = kInf;
        const RayContext* hit = nullptr;
        for (size_t v = 0; v < count; ++v) {
            double sigmaT = pick(layers[v]->m.sigmaT, ws.channel), tv;
            if (sigmaT > 0.0 && deltaTrack(*layers[v], sigmaT, x, w, t, rng, tv, counters) && tv < t) {
                t = tv;
                hit = layers[v];
            }
        }
        if (!hit) {
            // With |g| = 1 the phase function is a delta that next-event estimation cannot hit: light reaches
            // such a path only when it escapes, where the environment is counted instead.
            if (lastDelta) L += beta * ws.environment;
            break;
        }
        const RayContext& ctx = *hit;
        x += t * w;
        ++counters.inscatter;
        beta *= pick(ctx.m.sigmaS, ws.channel) / pick(ctx.m.sigmaT, ws.channel);
        if (ctx.color) {  // per scattering event, not per sample
            ++counters.colorLookups;
            beta *= ctx.color->at(x, ctx.filter);
        }
        lastDelta = std::abs(ctx.m.g) >= 1.0;
        if (lastDelta) {
            w = ctx.m.g > 0 ? w : -w;
            continue;
        }
        // Next-event estimation: light travels along -toLight, scatters into -w.
        for (const Light& l : ctx.lights) {
            glm::dvec3 toLight, radiance;
            double dist;
            if (!lightGeometry(l, x, toLight, dist, radiance)) continue;
            double phase = hgPhase(glm::dot(toLight, w), ctx.m.g);
            if (phase <= 0.0) continue;
            L += beta * phase * radiance * toLightThroughAll(l, x, toLight, dist);
        }
        if (env) {
            // The environment is constant, so sampling its direction from the phase function makes the
            // estimate environment * transmittance (phase / pdf = 1).
            glm::dvec3 wl = directionAround(w, hgSampleCos(ctx.m.g, rng.uniform()), rng.uniform());
            glm::dvec3 T(1.0);
            for (size_t v = 0; v < count; ++v) {
                ++counters.shadowRays;
                T *= transmittance(*layers[v], x, wl, kInf, counters);
            }
            L += beta * ws.environment * T;
        }
        // Continue: the new direction from the phase function around the current one.
        w = directionAround(w, hgSampleCos(ctx.m.g, rng.uniform()), rng.uniform());
        if (bounce >= 3) {  // Russian roulette on a path that carries little
            double q = std::min(1.0, std::max(beta.x, std::max(beta.y, beta.z)) * 4.0);
            if (rng.uniform() >= q) break;
            beta /= q;
        }
    }
    if (ws.channel < 0) return L;
    glm::dvec3 one(0.0);
    one[ws.channel] = 3.0 * L[ws.channel];  // a path carries one channel chosen with probability 1/3
    return one;
}

} // namespace brume
