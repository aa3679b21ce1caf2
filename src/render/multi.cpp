#include "brume/render/multi.h"
#include "brume/core/error.h"
#include "brume/render/pathtrace.h"
#include "brume/render/phase.h"
#include "inscatter.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace brume {
namespace {

struct Layer {  // fixed for the frame
    RayContext ctx;
    glm::dvec3 emission;
};

struct LayerRay {  // one camera ray through one layer
    CellRay r;
    OpticalDepthProfile profile;
};

inline glm::dvec3 expNeg(const glm::dvec3& tau) { return glm::exp(-tau); }

} // namespace

RenderPlan makeMultiPlan(const std::vector<VolumeLayer>& layers, const std::vector<LightDesc>& lights,
                         const IntegratorDesc& integ)
{
    RenderPlan plan;
    plan.explain.push_back("volumes: " + std::to_string(layers.size()) +
                           ", each walked with its own DDA, composited exactly over the merged intervals");
    for (size_t i = 0; i < layers.size(); ++i) {
        const MediumDesc& m = layers[i].medium;
        if (!m.emissionGrid.empty() || !m.temperatureGrid.empty() || !m.colorGrid.empty())
            throw UsageError("volumes[" + std::to_string(i) + "]: emission, temperature and colour grids work with one volume per scene only");
        RenderPlan p = makePlan(m, lights, integ, layers[i].vol->tree.hasDensity());
        plan.emission = plan.emission || p.emission;
        plan.scattering = plan.scattering || p.scattering;
        plan.multipleScattering = plan.multipleScattering || p.multipleScattering;
        if (i == 0) {
            plan.lights = p.lights;
            plan.environment = p.environment;
        }
        for (const std::string& line : p.explain) plan.explain.push_back("volume[" + std::to_string(i) + "] " + line);
    }
    if (integ.type == IntegratorType::March) throw UsageError("several volumes are rendered by the exact integrator only");
    if (integ.shadowCache && plan.scattering)
        plan.explain.push_back("transmittance cache: not used with several volumes; shadows are exact rays through all of them");
    return plan;
}

Image renderFrameMulti(const Camera& camera, const std::vector<VolumeLayer>& layers, const RenderPlan& plan,
                       const IntegratorDesc& integ, const FilmDesc& film, const RenderOptions& opts, RenderStats& stats)
{
    std::vector<Layer> base(layers.size());
    for (size_t v = 0; v < layers.size(); ++v) {
        const MediumDesc& md = layers[v].medium;
        RayContext& c = base[v].ctx;
        c.vol = layers[v].vol;
        c.filter = integ.filter;
        c.threshold = 0.0;  // each layer's own walk must not stop: only the sum decides
        c.m.sigmaS = md.sigmaS * md.densityScale;
        c.m.sigmaT = md.sigmaA * md.densityScale + c.m.sigmaS;
        c.m.g = md.g;
        base[v].emission = md.emission * md.densityScale;
    }
    // Light reaching x through every volume, exact.
    auto transmittanceAll = [&](const glm::dvec3& x, const glm::dvec3& toLight, double dist, WalkCounters& counters) {
        glm::dvec3 T(1.0);
        for (const Layer& l : base) {
            ++counters.shadowRays;
            T *= transmittance(l.ctx, x, toLight, dist, counters);
        }
        return T;
    };

    // The exact composite of every volume along one ray; in-scattering only when `scatter`.
    auto trace = [&](const glm::dvec3& o, const glm::dvec3& d, bool scatter, WalkCounters& counters) {
        // Per-thread scratch, reused by every ray: no allocation once the profiles have grown.
        thread_local std::vector<LayerRay> rays;
        thread_local std::vector<double> ts;
        rays.resize(base.size());
        ts.clear();
        double cellsPerT = 0.0;
        for (size_t v = 0; v < base.size(); ++v) {
            LayerRay& lr = rays[v];
            lr.r = toCellRay(*base[v].ctx.vol, base[v].ctx.filter, o, d);
            recordProfile(base[v].ctx, lr.r, lr.profile, counters);
            lr.profile.boundaries(ts);
            cellsPerT = std::max(cellsPerT, glm::length(lr.r.d));
        }
        std::sort(ts.begin(), ts.end());
        ts.erase(std::unique(ts.begin(), ts.end()), ts.end());
        RayResult res;
        // Optical depth of every volume together over [a, b], and the source of light `l` at t: the
        // mixture's albedo at t (each volume's scattering weighted by its density and phase function) times
        // the light's radiance and its transmittance through every volume (inscatter.h).
        auto depth = [&](double a, double b) {
            glm::dvec3 tau(0.0);
            for (size_t v = 0; v < base.size(); ++v)
                tau += base[v].ctx.m.sigmaT * (rays[v].profile.to(b, rays[v].r) - rays[v].profile.to(a, rays[v].r));
            return tau;
        };
        // As in the one-volume kernel, a shadow ray that would run inside a cell face of any volume is
        // taken from a point moved by `side` into the piece.
        auto source = [&](const Light& light, double t, double side, bool* onFace) {
            ++counters.inscatter;
            glm::dvec3 x = o + t * d, toLight, radiance;
            double dist;
            if (!lightGeometry(light, x, toLight, dist, radiance)) return glm::dvec3(0.0);
            for (size_t v = 0; v < base.size(); ++v) {
                const CellRay& cr = rays[v].r;
                if (!grazesFace(cr.o + t * cr.d, glm::dmat3(base[v].ctx.vol->indexFromWorld) * toLight)) continue;
                if (onFace) *onFace = true;
                t += side;
                x = o + t * d;
                break;
            }
            glm::dvec3 scatter(0.0), extinction(0.0);
            for (size_t v = 0; v < base.size(); ++v) {
                double rho = rays[v].profile.density(t, rays[v].r);
                if (rho <= 0.0) continue;
                scatter += base[v].ctx.m.sigmaS * rho * hgPhase(glm::dot(-toLight, -d), base[v].ctx.m.g);
                extinction += base[v].ctx.m.sigmaT * rho;
            }
            if (!(scatter.x > 0 || scatter.y > 0 || scatter.z > 0)) return glm::dvec3(0.0);
            glm::dvec3 albedo(extinction.x > 0 ? scatter.x / extinction.x : 0.0, extinction.y > 0 ? scatter.y / extinction.y : 0.0,
                              extinction.z > 0 ? scatter.z / extinction.z : 0.0);
            return albedo * radiance * transmittanceAll(x, toLight, dist, counters);
        };
        const double nudge = 1e-6 / std::max(cellsPerT, 1e-300);
        thread_local std::vector<SourceSample> last;
        if (scatter) last.assign(plan.lights.size(), SourceSample{std::numeric_limits<double>::quiet_NaN(), glm::dvec3(0.0)});
        for (size_t k = 0; k + 1 < ts.size(); ++k) {
            double a = ts[k], b = ts[k + 1];
            int n = scatter ? int(std::min(1e6, std::max(1.0, std::ceil((b - a) * cellsPerT)))) : 1;
            for (int i = 0; i < n; ++i) {
                double pa = a + (b - a) * i / n, pb = i + 1 == n ? b : a + (b - a) * (i + 1) / n;
                glm::dvec3 tau(0.0), E(0.0);
                for (size_t v = 0; v < base.size(); ++v) {
                    double I = rays[v].profile.to(pb, rays[v].r) - rays[v].profile.to(pa, rays[v].r);
                    tau += base[v].ctx.m.sigmaT * I;
                    E += base[v].emission * I;
                }
                if (scatter && (tau.x > 0 || tau.y > 0 || tau.z > 0))
                    for (size_t l = 0; l < plan.lights.size(); ++l) {
                        const Light& light = plan.lights[l];
                        auto src = [&](double t) { return source(light, t, nudge, nullptr); };
                        SourceSample& sa = last[l];
                        if (sa.t != pa) sa = {pa, src(pa)};
                        bool onFace = false;
                        SourceSample sb{pb, source(light, pb, -nudge, &onFace)};
                        res.L += res.T * inscatterPiece(sa, sb, tau, src, depth, base[0].ctx.inscatter, 0, counters.inscatterLimited);
                        sa = onFace ? SourceSample{std::numeric_limits<double>::quiet_NaN(), glm::dvec3(0.0)} : sb;
                    }
                // Emission distributed like the extinction inside the piece: exact for one volume.
                for (int c = 0; c < 3; ++c)
                    res.L[c] += res.T[c] * E[c] * (tau[c] > 0.0 ? -std::expm1(-tau[c]) / tau[c] : 1.0);
                res.T *= expNeg(tau);
            }
            if (std::max(res.T.x, std::max(res.T.y, res.T.z)) < integ.threshold) break;
        }
        return res;
    };

    // Random walks through all volumes, for multiple scattering.
    std::vector<RayContext> walkCtx;
    for (const Layer& l : base) {
        walkCtx.push_back(l.ctx);
        walkCtx.back().lights = plan.lights;
        walkCtx.back().threshold = integ.threshold;
    }
    std::vector<const RayContext*> walkLayers;
    for (const RayContext& c : walkCtx) walkLayers.push_back(&c);
    bool grey = true;
    for (const RayContext& c : walkCtx)
        grey = grey && c.m.sigmaT.x == c.m.sigmaT.y && c.m.sigmaT.x == c.m.sigmaT.z && c.m.sigmaS.x == c.m.sigmaS.y &&
               c.m.sigmaS.x == c.m.sigmaS.z;
    WalkSettings walk;
    walk.bounces = integ.bounces;
    walk.environment = plan.environment;

    return renderTiles(camera.width, camera.height, plan.environment, film, opts, stats,
                       [&](int x, int y, WalkCounters& counters, OpticalDepthProfile&) {
        glm::dvec3 o, d;
        if (!plan.multipleScattering) {
            camera.ray(x + 0.5, y + 0.5, o, d);
            return trace(o, d, plan.scattering, counters);
        }
        return stratifiedPixel(camera, integ, x, y, [&](const glm::dvec3& so, const glm::dvec3& sd, Rng& rng) {
            RayResult ea = trace(so, sd, false, counters);
            WalkSettings ws = walk;
            ws.channel = grey ? -1 : int(rng.next() % 3u);
            ea.L += walkRadiance(walkLayers.data(), walkLayers.size(), ws, so, sd, rng, counters);
            return ea;
        });
    });
}

} // namespace brume
