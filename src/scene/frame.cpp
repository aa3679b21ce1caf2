// A loaded scene's frames: rendered, stamped with how they were made, and the cheapest setting for an error.
#include "brume/brume.h"
#include "brume/core/error.h"
#include "brume/scene/frames.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>

namespace brume {

namespace {

RenderOptions renderOptions(const Scene& scene, const FrameRequest& r)
{
    RenderOptions o = r.options;
    if (!r.camera && !o.cameraAt) o.cameraAt = scene.cameraAt;
    return o;
}

} // namespace

Image renderFrame(const Scene& scene, const FrameRequest& request, RenderStats& stats)
{
    return renderFrame(request.camera.value_or(scene.camera), scene.plan, scene.desc.film, renderOptions(scene, request), stats);
}

void stampFrame(Image& img, const Camera& c, const std::string& command, const RenderPlan& plan, const RenderStats& st)
{
    auto stat = [&](const char* name, double v) {
        char b[64];
        std::snprintf(b, sizeof b, "%.17g", v);
        img.attributes.emplace_back(std::string(kStatsPrefix) + name, b);
    };
    stat("rays", double(st.rays));
    stat("cells", double(st.cells));
    stat("samples", double(st.samples));
    stat("shadow_rays", double(st.shadowRays));
    stat("inscatter", double(st.inscatter));
    stat("cache_rays", double(st.cacheRays));
    stat("seconds", st.seconds);
    stat("cache_seconds", st.cacheSeconds);
    stat("pixel_seconds", st.pixelSeconds);
    img.attributes.emplace_back("brume/version", BRUME_VERSION);
    img.attributes.emplace_back("brume/command", command);
    std::string settings;
    for (const std::string& line : plan.explain) settings += (settings.empty() ? "" : "\n") + line;
    img.attributes.emplace_back("brume/plan", settings);
    char b[400];
    std::snprintf(b, sizeof b, "%s eye %.9g,%.9g,%.9g look_at %.9g,%.9g,%.9g up %.9g,%.9g,%.9g fov_deg %.9g ortho_width %.9g",
                  c.type == CameraType::Perspective ? "persp" : "ortho", c.eye.x, c.eye.y, c.eye.z, c.lookAt.x, c.lookAt.y, c.lookAt.z,
                  c.up.x, c.up.y, c.up.z, c.fovDeg, c.orthoWidth);
    img.attributes.emplace_back("brume/camera", b);
    // Camera axes: right, up, back (= -forward); world -> camera is the transpose of that rotation after
    // the translation by -eye; row-vector form: p_cam = p_world * M.
    const glm::dvec3 r = c.right(), u = c.upVector(), k = -c.forward();
    const glm::dvec3 t(-glm::dot(r, c.eye), -glm::dot(u, c.eye), -glm::dot(k, c.eye));
    img.worldToCamera = {float(r.x), float(u.x), float(k.x), 0.f, float(r.y), float(u.y), float(k.y), 0.f,
                         float(r.z), float(u.z), float(k.z), 0.f, float(t.x), float(t.y), float(t.z), 1.f};
}

// Each setting of the frontier renders a sparse, regular sample of the frame's own pixels, as does the
// reference (exact shadows, trilinear; random walks at 4 x 256 spp); the sample's RMSE estimates the
// frame's. Its time predicts the frame's: the part that grows with the pixels scaled by their count, plus
// what does not (a transmittance cache's build, which a chosen cache keeps for the frame). Settings are
// measured in order of their predicted cost, each predicted from a measured neighbour on its curve (effort
// ratios: a cache's in its build, the others' per pixel); the search stops once a measured setting meets
// the target and no unmeasured one is predicted cheaper. When none meets it, the reference's settings
// render the frame.
std::string chooseSetting(Scene& scene, double target, const FrameRequest& request)
{
    if (!(target > 0)) throw UsageError("--error: expected a positive RMSE");
    const auto start = std::chrono::steady_clock::now();
    const Camera& cam = scene.camera;
    const double pixels = double(cam.width) * double(cam.height);
    const int step = std::max(1, int(std::sqrt(pixels / 1024.0)));
    FrameRequest sample = request;
    sample.options.progress = false;
    sample.options.pixelStep = step;
    const RenderOptions opts = renderOptions(scene, sample);
    auto planFor = [&](const IntegratorChange& change, const char* preset = nullptr) {
        SceneDesc s = scene.desc;
        if (preset) applyQualityPreset(preset, s);
        change.apply(s.integrator);
        LoadedScene l = scene.loaded;
        l.integrator = s.integrator;
        try {
            return makePlan(l);
        } catch (const ValueError& e) {
            throw UsageError(e.what());
        }
    };
    // A frame's time: what it builds first (fixed: caches), the per-pixel part, and the rest (the full-size
    // image's allocation and the like: tens of ms, which the frame pays once).
    struct Timed { Image image; double fixed = 0, perPixel = 0, perCall = 0; };
    auto run = [&](const RenderPlan& p) {
        RenderStats st;
        Timed t{renderFrame(cam, p, scene.desc.film, opts, st)};
        t.fixed = st.cacheSeconds;
        t.perPixel = st.pixelSeconds / double(std::max<uint64_t>(1, st.rays));
        t.perCall = std::max(0.0, st.seconds - st.cacheSeconds - st.pixelSeconds);
        return t;
    };
    auto sampleRmse = [&](const Image& a, const Image& b) {
        double sum = 0.0;
        size_t n = 0;
        for (int y = step / 2; y < cam.height; y += step)
            for (int x = step / 2; x < cam.width; x += step) {
                const float *pa = a.pixel(x, y), *pb = b.pixel(x, y);
                for (int c = 0; c < 4; ++c) sum += double(pa[c] - pb[c]) * double(pa[c] - pb[c]);
                n += 4;
            }
        return std::sqrt(sum / double(std::max<size_t>(1, n)));
    };
    const RenderPlan& plan = scene.plan;
    const bool multiple = plan.multipleScattering;
    const int maxSpp = 256;
    // The reference: as brume bench's, on the sample. Early termination at 1e-6 changes a pixel by at most
    // 1e-6 of what lies behind: the reference keeps it for targets of 1e-4 and above (it is several times
    // cheaper), and goes without it below.
    Image reference;
    double referencePerPixel = 0;
    IntegratorChange exact;
    exact.type = IntegratorType::Exact;
    exact.filter = Filter::Trilinear;
    exact.threshold = target >= 1e-4 ? 1e-6 : 0.0;
    exact.shadowCache = false;
    exact.shadowStep = 0.0;
    if (!multiple) {
        Timed r = run(planFor(exact));
        reference = std::move(r.image);
        referencePerPixel = r.perPixel;
    } else {
        auto half = [&](uint64_t seed) {
            IntegratorChange c;
            c.spp = 2 * maxSpp;
            c.seed = seed;
            c.threshold = exact.threshold;
            c.shadowCache = false;
            c.shadowStep = 0.0;
            return run(planFor(c));
        };
        Timed a = half(101), b = half(202);
        reference = std::move(a.image);
        for (size_t i = 0; i < reference.rgba.size(); ++i) reference.rgba[i] = 0.5f * (reference.rgba[i] + b.image.rgba[i]);
        referencePerPixel = 0.5 * (a.perPixel + b.perPixel) / double(4 * maxSpp);  // per sample
    }
    const std::vector<Setting> settings = frontierSettings(plan.scattering, multiple, int(plan.layers.size()), maxSpp);
    struct Candidate {
        const Setting* s;
        bool measured = false;
        double predicted = 0, fixed = 0, perCallAndPixels = 0, err = 0;
        std::unique_ptr<RenderPlan> plan;
    };
    std::vector<Candidate> cands;
    for (const Setting& st : settings) cands.push_back({&st, false, 0.0, 0.0, 0.0, 0.0, nullptr});
    // A prediction from the nearest measured setting of the same method, by the ratio of efforts; the
    // exact shadows and the random walks from the reference; a method with nothing measured yet: 0 for its
    // first (cheapest) setting, so that it is measured, and unknown (infinite) for the rest.
    auto predict = [&](size_t i) {
        const Candidate& c = cands[i];
        if (c.measured) return c.predicted;
        const Candidate* near = nullptr;
        for (const Candidate& o : cands)
            if (o.measured && o.s->method == c.s->method &&
                (!near || std::abs(std::log(o.s->effort / c.s->effort)) < std::abs(std::log(near->s->effort / c.s->effort))))
                near = &o;
        if (near) {
            const double ratio = c.s->effort / near->s->effort;
            return c.s->effortInBuild ? near->fixed * ratio + near->perCallAndPixels : (near->fixed + near->perCallAndPixels) * ratio;
        }
        if (c.s->method == "exact shadows") return referencePerPixel * pixels;
        if (c.s->method == "random walk") return referencePerPixel * pixels * c.s->effort;
        for (size_t k = 0; k < cands.size(); ++k)
            if (cands[k].s->method == c.s->method) return k == i ? 0.0 : std::numeric_limits<double>::infinity();
        return 0.0;
    };
    int measured = 0;
    Candidate* best = nullptr;
    for (;;) {
        size_t next = cands.size();
        double nextCost = std::numeric_limits<double>::infinity();
        for (size_t i = 0; i < cands.size(); ++i) {
            if (cands[i].measured) continue;
            const double p = predict(i);
            if (p < nextCost) {
                nextCost = p;
                next = i;
            }
        }
        if (next == cands.size() || (best && best->predicted <= nextCost)) break;
        Candidate& c = cands[next];
        c.plan = std::make_unique<RenderPlan>(planFor(c.s->change));
        Timed t = run(*c.plan);
        c.measured = true;
        ++measured;
        c.fixed = t.fixed;
        c.perCallAndPixels = t.perCall + t.perPixel * pixels;
        c.predicted = c.fixed + c.perCallAndPixels;
        c.err = sampleRmse(reference, t.image);
        if (c.err <= target && (!best || c.predicted < best->predicted)) {
            if (best) best->plan.reset();  // keep only the chosen plan (and its caches)
            best = &c;
        } else {
            c.plan.reset();
        }
    }
    const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    char line[512];
    if (best) {
        std::snprintf(line, sizeof line,
                      "%s, %s (RMSE %.3g on %d x %d sampled pixels against the exact reference; predicted %.3g s for the frame; "
                      "chosen in %.3g s, %.3g s of it building the cache the frame keeps; %d of %zu settings measured)",
                      best->s->method.c_str(), best->s->label.c_str(), best->err, (cam.width + step - 1 - step / 2) / step,
                      (cam.height + step - 1 - step / 2) / step, best->predicted, took, best->fixed, measured, settings.size());
        scene.plan = std::move(*best->plan);
    } else {
        std::snprintf(line, sizeof line, "the reference's settings: no setting reached RMSE %g on the sampled pixels (chosen in %.3g s)",
                      target, took);
        scene.plan = multiple ? planFor({}, "reference") : planFor(exact);
    }
    return line;
}

} // namespace brume
