#include "brume/render/renderer.h"
#include "describe.h"
#include "brume/core/error.h"
#include "brume/core/progress.h"
#include "brume/render/aov.h"
#include "brume/render/layered.h"
#include "brume/render/motion.h"
#include "brume/render/surfaces.h"
#include "brume/render/pathtrace.h"
#include "brume/render/shadow_cache.h"

#include <tbb/blocked_range2d.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <mutex>
#include <cstdio>

namespace brume {

double pixelJitter(uint64_t seed, int x, int y)
{
    // splitmix64 of (seed, x, y): well mixed, and the same for any thread schedule.
    uint64_t z = seed * 0x9E3779B97F4A7C15ull + (uint64_t(uint32_t(y)) << 32 | uint32_t(x)) + 0x632BE59BD9B4E019ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return double(z >> 11) * 0x1.0p-53;
}

ChosenCoefficients chooseCoefficients(const Volume& vol, bool trilinear, bool lit)
{
    ChosenCoefficients c;
    glm::dvec3 lo, hi;
    vol.densityBoundsWorld(trilinear, lo, hi);
    c.extent = (hi.x - lo.x + hi.y - lo.y + hi.z - lo.z) / 3.0;
    c.meanDensity = vol.tree.meanDensity();
    if (!(c.extent > 0.0) || !(c.meanDensity > 0.0)) return c;
    c.sigmaT = kChosenDepth / (c.meanDensity * c.extent);
    c.sigmaS = lit ? kChosenAlbedo * c.sigmaT : 0.0;
    c.sigmaA = c.sigmaT - c.sigmaS;
    return c;
}

LightDesc defaultKeyLight(const Camera& cam)
{
    // Travelling right, down and away from the camera: lit from the upper left, the shadows falling to the
    // lower right, as a portrait's key light.
    glm::dvec3 forward = glm::normalize(cam.lookAt - cam.eye);
    glm::dvec3 right = glm::normalize(glm::cross(forward, cam.up)), up = glm::cross(right, forward);
    LightDesc l;
    l.direction = glm::normalize(0.55 * right - 0.6 * up + 0.58 * forward);
    l.color = kKeyColor;
    l.intensity = kKeyIntensity;
    return l;
}

namespace {
// A transfer function in the grid's stored values: a colormap placed across its range (the one given, else
// the grid's values), and every value less the grid's valueOffset (volume.h), so that the function reads
// the true values of a scan stored shifted.
TransferFunction placedTransfer(const TransferFunction& tf, const Volume& vol)
{
    if (tf.relative && !tf.rangeGiven) {
        const Range r = vol.tree.valueRange();
        const double lo = std::max(0.0, double(r.lo)), hi = std::max(lo + 1e-30, double(r.hi));
        return tf.mapped(lo, hi);  // already in stored values
    }
    TransferFunction t = tf.relative ? tf.mapped(tf.rangeLo, tf.rangeHi) : tf;
    for (TransferPoint& p : t.points) p.value -= vol.valueOffset;
    return t;
}

// The values a grid holds in stored units (its empty space, 0, included); true values are these plus
// the grid's valueOffset.
std::pair<double, double> storedRange(const Volume& vol)
{
    const Range r = vol.tree.valueRange();
    return {std::min(0.0, double(r.lo)), std::max(0.0, double(r.hi))};
}

// "lo .. hi" in true values.
std::string rangeText(const Volume& vol)
{
    const auto [lo, hi] = storedRange(vol);
    char b[160];
    std::snprintf(b, sizeof b, "%g .. %g", lo + vol.valueOffset, hi + vol.valueOffset);
    return b;
}

// Why a transfer function (in stored values) shows nothing of the grid, or empty.
std::string transparentOver(const TransferFunction& placed, const Volume& vol, const std::string& tag)
{
    const auto [lo, hi] = storedRange(vol);
    if (placed.maxExtinction(lo, hi) > 0.0) return "";
    // Where it is not transparent: between the points around those of positive opacity.
    const auto& p = placed.points;
    size_t first = p.size(), last = 0;
    for (size_t i = 0; i < p.size(); ++i)
        if (p[i].opacity > 0.0) first = std::min(first, i), last = i;
    if (first == p.size()) return tag + "--tf: the transfer function's opacity is 0 everywhere: nothing is drawn";
    char where[120], b[500];
    const double a = first == 0 ? 0.0 : p[first - 1].value + vol.valueOffset, z = last + 1 == p.size() ? 0.0 : p[last + 1].value + vol.valueOffset;
    if (first == 0) std::snprintf(where, sizeof where, "below %g", z);
    else if (last + 1 == p.size()) std::snprintf(where, sizeof where, "above %g", a);
    else std::snprintf(where, sizeof where, "between %g and %g", a, z);
    std::snprintf(b, sizeof b, "%s--tf: the transfer function is transparent over the data's values (%g .. %g): its opacity is above 0 only "
                  "%s, so nothing is drawn (another preset, --tf-range, or a colormap fits the data)",
                  tag.c_str(), lo + vol.valueOffset, hi + vol.valueOffset, where);
    return b;
}

// The isovalues (true values) that can cross the grid, in stored values; those that cannot (at or below
// its smallest value, which is empty space, or above its largest) are dropped with a warning each.
std::vector<IsoSurface> isovaluesInside(const std::vector<IsoSurface>& given, const Volume* vol, const std::string& tag,
                                        std::vector<std::string>& warnings)
{
    std::vector<IsoSurface> out;
    const double offset = vol ? vol->valueOffset : 0.0;
    const auto [lo, hi] = vol ? storedRange(*vol) : std::pair<double, double>{0.0, 0.0};
    for (IsoSurface s : given) {
        const double v = s.value;
        s.value -= offset;  // in stored values
        if (s.value > 0.0 && s.value <= hi) {
            out.push_back(s);
            continue;
        }
        char b[300];
        std::snprintf(b, sizeof b, "%s--iso %g is %s the data's values (%g .. %g): that surface is not drawn", tag.c_str(), v,
                      s.value <= 0.0 ? "at or below the smallest of" : "above", lo + offset, hi + offset);
        warnings.push_back(b);
    }
    return out;
}

// The Blinn-Phong factors and normals a medium asks for, and the frame's lights.
void setShading(DvrShading& sh, const ShadingDesc& d, const std::vector<Light>& lights)
{
    sh.ambient = d.ambient;
    sh.diffuse = d.diffuse;
    sh.specular = d.specular;
    sh.shininess = d.shininess;
    sh.smoothNormals = d.smoothNormals;
    sh.lights = lights;
}

// Pre-classification: the transfer function applied at every voxel, giving an extinction grid (a density
// layer with sigma_t 1) and associated-colour grids C kappa (emission layers, one per channel, or one where
// the colours are grey), which the layered integrator interpolates and composites.
void addPreClassified(RenderPlan& plan, const Volume& vol, const TransferFunction& tf, const std::string& tag,
                      std::vector<std::string>& explain)
{
    auto derived = [&](const std::function<float(float)>& f, const std::string& what) {
        auto v = std::make_shared<Volume>(vol);
        v->tree = mapValues(vol.tree, [&](float x) { return x > 0.f ? f(x) : 0.f; });
        v->gridName = vol.gridName + " (" + what + ")";
        plan.owned.push_back(v);
        return v.get();
    };
    const Volume* kappa = derived([&](float x) { return float(tf.extinction(x)); }, "extinction");
    MediumCoeffs unit;
    unit.sigmaT = glm::dvec3(1.0);
    plan.layers.push_back({kappa, densityMedium(unit), tag + "grid '" + kappa->gridName + "'"});
    bool grey = true, emits = false;
    for (const TransferPoint& p : tf.points) {
        grey = grey && p.color.x == p.color.y && p.color.x == p.color.z;
        emits = emits || (p.opacity > 0.0 && positive(p.color));
    }
    if (emits)
        for (int c = 0; c < (grey ? 1 : 3); ++c) {
            const Volume* e = derived([&](float x) { return float(tf.color(x)[c] * tf.extinction(x)); },
                                      grey ? "associated colour" : std::string("associated ") + "rgb"[c]);
            glm::dvec3 unitColour(grey ? 1.0 : 0.0);
            if (!grey) unitColour[c] = 1.0;
            plan.layers.push_back({e, emissionGridMedium(1.0, unitColour), tag + "grid '" + e->gridName + "'"});
        }
    explain.push_back(tag + "classification: pre (the transfer function applied at the voxels; extinction and associated colour "
                      "interpolated, " + std::to_string(emits ? (grey ? 1 : 3) : 0) + " colour grid(s) beside the extinction grid)");
}
} // namespace

LoadedScene LoadedScene::single(const Volume* vol, const MediumDesc& medium, const std::vector<LightDesc>& lights,
                                const IntegratorDesc& integ)
{
    LoadedScene s;
    s.volumes.push_back(SceneVolume{vol, medium});
    s.lights = lights;
    s.integrator = integ;
    return s;
}

struct ShadowCacheStore {
    struct Entry {
        const Volume* vol;
        const Surfaces* occluders;  // its leaves' "a surface may block" flags
        Filter filter;
        bool directional;
        glm::dvec3 where;  // directional: the direction; point: the position
        int stride;
        CacheBuild build;
        std::unique_ptr<ShadowCache> cache;
    };
    std::mutex mutex;
    std::vector<Entry> entries;
};

RenderPlan makePlan(const LoadedScene& scene)
{
    RenderPlan plan;
    plan.shadowCaches = std::make_shared<ShadowCacheStore>();
    const IntegratorDesc& integ = scene.integrator;
    plan.integrator = integ;
    int unused = 0;
    for (const LightDesc& l : scene.lights) {
        glm::dvec3 radiance = l.color * l.intensity;
        if (!positive(radiance)) { ++unused; continue; }
        if (l.type == LightDesc::Type::Environment) { plan.environment += radiance; continue; }
        Light out;
        out.type = l.type == LightDesc::Type::Point ? Light::Type::Point : Light::Type::Directional;
        out.direction = glm::normalize(l.direction);
        out.position = l.position;
        out.radiance = radiance;
        plan.lights.push_back(out);
    }
    auto& x = plan.explain;
    std::vector<std::string> perVolume;  // printed after the layers and the kernel
    const size_t nVolumes = scene.volumes.size();
    if (nVolumes > 1) x.push_back("volumes: " + std::to_string(nVolumes) + ", each walked with its own DDA, composited exactly over the merged intervals");
    bool scatters = false;
    bool moving = false;  // a layer moves with a velocity grid (motion blur)
    for (size_t i = 0; i < nVolumes; ++i) {
        const SceneVolume& sv = scene.volumes[i];
        const MediumDesc& md = sv.medium;
        const std::string tag = nVolumes > 1 ? "volume[" + std::to_string(i) + "] " : "";
        const size_t firstLayer = plan.layers.size();
        const bool density = sv.density && sv.density->tree.hasDensity() && md.densityScale > 0.0;
        const bool fromGrids = !md.emissionGrid.empty() || !md.temperatureGrid.empty();
        const bool layerScatters = density && positive(md.sigmaS);
        scatters = scatters || layerScatters;
        if (md.shading.on && !md.transfer && md.isosurfaces.empty())
            throw UsageError(tag + "--shade shades a transfer function's volume (--tf) or isosurfaces (--iso): without either it changes nothing");
        if (md.shading.on && integ.blend != Blend::Composite)
            throw UsageError(tag + "--shade does not apply to --blend projections (a projection shows one value per ray, unlit)");
        MediumCoeffs c;
        c.sigmaS = md.sigmaS * md.densityScale;
        c.sigmaT = md.sigmaA * md.densityScale + c.sigmaS;
        c.emission = fromGrids ? glm::dvec3(0.0) : md.emission * md.densityScale;
        c.g = md.g;
        const bool lit = layerScatters && (!plan.lights.empty() || (integ.bounces > 0 && positive(plan.environment)));
        const ColorGrid* color = nullptr;
        if (!md.colorGrid.empty() && lit) {
            if (!sv.color) throw UsageError(tag + "colour grid '" + md.colorGrid + "' was not loaded");
            color = sv.color;
        }
        if (density && md.transfer) {
            const TransferFunction placed = placedTransfer(*md.transfer, *sv.density);
            const std::string clear = transparentOver(placed, *sv.density, tag);
            if (!clear.empty() && md.isosurfaces.empty() && nVolumes == 1 && !scene.surfaces && !scene.slicePlane) plan.blank = clear;
            if (md.preClassify) {
                if (md.shading.on || md.gradientOpacity || !md.isosurfaces.empty())
                    throw UsageError(tag + "--shade, --tf-gradient and --iso apply to post-classification (the value itself): drop --classify pre");
                addPreClassified(plan, *sv.density, placed, tag, perVolume);
            } else {
                plan.layers.push_back({sv.density, transferMedium(placed), tag + "grid '" + sv.density->gridName + "'", md.shading.on});
                if (!md.isosurfaces.empty()) {
                    if (integ.type != IntegratorType::Exact || integ.filter != Filter::Trilinear)
                        throw UsageError(tag + "--iso inside --tf is composited by the exact integrator with the trilinear filter");
                    auto stored = std::make_shared<std::vector<IsoSurface>>(isovaluesInside(md.isosurfaces, sv.density, tag, plan.warnings));
                    plan.layers.back().isosurfaces = stored;
                    std::string vals;
                    for (const IsoSurface& s : *stored) {
                        char b[40];
                        std::snprintf(b, sizeof b, "%s%g", vals.empty() ? "" : ", ", s.value + sv.density->valueOffset);  // as given
                        vals += b;
                    }
                    perVolume.push_back(tag + "isosurfaces inside the transfer function: " + vals +
                                        ": the ray is cut where the value crosses them (the cubic's roots) and each is composited there, "
                                        "Blinn-Phong with the scene's lights (exact shadow rays through the volumes and the surfaces) "
                                        "or a headlight");
                    setShading(plan.shading, md.shading, plan.lights);
                }
                if (md.gradientOpacity) {
                    if (integ.type != IntegratorType::March && integ.type != IntegratorType::Slices)
                        throw UsageError(tag + "--tf-gradient makes extinction depend on the gradient, which no closed form or table "
                                               "follows: use --integrator march or slices");
                    plan.layers.back().gradientOpacity = std::make_shared<GradientOpacity>(*md.gradientOpacity);
                    perVolume.push_back(tag + "gradient opacity: extinction and colour times a factor of |grad| at each sample");
                }
            }
            if (md.shading.on) {
                const Volume& v = *sv.density;
                const double voxel = std::min(v.voxelSize.x, std::min(v.voxelSize.y, v.voxelSize.z));
                DvrShading& sh = plan.shading;
                setShading(sh, md.shading, plan.lights);
                sh.on = true;
                sh.gradientScale = md.shading.gradientScale > 0 ? md.shading.gradientScale
                                                                : std::max(1e-300, 0.1 * double(v.tree.valueRange().hi) / voxel);
                char b[300];
                std::snprintf(b, sizeof b,
                              "shading: Blinn-Phong (ambient %g, diffuse %g, specular %g, shininess %g) with %s, normal from the %s "
                              "gradient, full at |grad| >= %g per world unit and blended towards unshaded below",
                              sh.ambient, sh.diffuse, sh.specular, sh.shininess,
                              plan.lights.empty() ? "a headlight" : (std::to_string(plan.lights.size()) + " scene light(s)").c_str(),
                              integ.filter == Filter::Nearest ? "voxels' central-difference"
                              : sh.smoothNormals               ? "smooth (voxels' central differences interpolated)"
                                                               : "trilinear interpolant's exact",
                              sh.gradientScale);
                perVolume.push_back(tag + b);
            }
            if (md.transfer->relative) {
                char buf[200];
                std::snprintf(buf, sizeof buf, "colormap range: %g to %g (%s)", placed.points.front().value + sv.density->valueOffset,
                              placed.points.back().value + sv.density->valueOffset,
                              md.transfer->rangeGiven ? "--tf-range" : "the data's value range");
                perVolume.push_back(tag + buf);
            }
            perVolume.push_back(tag + "transfer function: colour and opacity from the value (sigma_a, sigma_s, emission and "
                                "density_scale unused); optical depth exact per cubic piece between control values, emission "
                                "by 3-point Gauss-Legendre per piece, halved while its depth exceeds 0.6 (below 2.3e-8 relative where the colour is "
                                "linear over the piece; colour-only kinks, a colormap's 256 entries, are not cut: up to about 3e-3)");
        } else if (density) {
            plan.layers.push_back({sv.density, densityMedium(c, color), tag + "density '" + sv.density->gridName + "'"});
        }
        if (!density)
            perVolume.push_back(tag + "volume: off (no density, or density_scale 0): " + (fromGrids ? "only its grids' emission is seen" : "every ray sees the background"));
        if (fromGrids) {
            const glm::dvec3 colour = positive(md.emission) ? md.emission : glm::dvec3(1.0);
            auto add = [&](const std::string& name, const Volume* grid, bool temperature) {
                if (name.empty()) return;
                if (!grid) throw UsageError(tag + (temperature ? "temperature" : "emission") + " grid '" + name + "' was not loaded");
                plan.layers.push_back({grid, temperature ? blackbodyMedium(md.temperatureScale, md.temperatureOffset, colour * md.emissionScale)
                                                         : emissionGridMedium(md.emissionScale, colour),
                                       tag + (temperature ? "temperature" : "emission") + " grid '" + name + "'"});
            };
            add(md.emissionGrid, sv.emission, false);
            add(md.temperatureGrid, sv.temperature, true);
            perVolume.push_back(tag + "emission: from the grids (emission proportional to density is off), 3-point Gauss-Legendre per piece against the exact transmittance");
        } else if (density && md.transfer) {
            perVolume.push_back(tag + "emission: the transfer function's associated colour C(v) kappa(v)");
        } else {
            perVolume.push_back(tag + (density && positive(c.emission) ? "emission: on (emission " + rgb(md.emission) + ", proportional to density)"
                                                               : std::string("emission: off (") + (density ? "emission is 0" : "no density") + "): no emission terms"));
        }
        if (!md.colorGrid.empty())
            perVolume.push_back(tag + "colour: sigma_s multiplied by vec3 grid '" + md.colorGrid + "'" + (color ? "" : " (unused: nothing scatters)"));
        plan.colored = plan.colored || color;
        if (!md.velocityGrid.empty() && scene.motionBlur) {
            if (!sv.velocity) throw UsageError(tag + "velocity grid '" + md.velocityGrid + "' was not loaded");
            for (size_t k = firstLayer; k < plan.layers.size(); ++k) plan.layers[k].velocity = sv.velocity;
            moving = moving || plan.layers.size() > firstLayer;
            perVolume.push_back(tag + "motion: its layers move with vec3 grid '" + md.velocityGrid + "' (largest speed " +
                                std::to_string(sv.velocity->maxSpeed()) + " world units per second)");
        }
    }
    for (const Layer& l : plan.layers) plan.emission = plan.emission || l.medium->emits();
    plan.scattering = scatters && !plan.lights.empty();
    plan.multipleScattering = scatters && integ.bounces > 0 && (!plan.lights.empty() || positive(plan.environment));
    plan.shadowCache = integ.shadowCache && plan.scattering;
    // What motion blur and meshes, which work on each camera ray, do not go with (empty: nothing).
    auto perRayConflict = [&]() -> std::string {
        if (plan.multipleScattering) return "random walks (--bounces)";
        if (integ.type == IntegratorType::PreIntegrated || integ.type == IntegratorType::Slices)
            return "--integrator preintegrated or slices";
        if (integ.blend != Blend::Composite) return "--blend";
        for (const SceneVolume& sv : scene.volumes)
            if (!sv.medium.isosurfaces.empty()) return "--iso";
        return "";
    };
    if (scene.motionBlur) {
        const MotionBlurDesc& mb = *scene.motionBlur;
        std::string why = perRayConflict();
        if (why.empty() && integ.backToFront) why = "--order back-to-front";
        if (!why.empty()) throw UsageError("motion blur does not go with " + why + " yet");
        plan.motionBlur = mb;
        char b[300];
        std::snprintf(b, sizeof b,
                      "motion blur: %d samples per pixel over the shutter [%g, %g] frames at %g fps (stratified, shifted per pixel); "
                      "%s; the camera moves along its keys where it has them",
                      mb.samples, mb.open, mb.close, mb.fps,
                      moving ? "layers with a velocity grid are read at x - v(x) dt" : "no velocity grid: nothing in the volume moves");
        x.push_back(b);
    }
    if (scene.surfaces && scene.surfaces->triangles() > 0) {
        const std::string why = perRayConflict();
        if (!why.empty()) throw UsageError("meshes do not go with " + why + " yet");
        plan.surfaces = scene.surfaces;
    }
    MediumCoeffs unusedCoeffs;
    // Back to front is the layered integrators' (they keep each piece).
    const bool oneProportional = plan.layers.size() == 1 && plan.layers[0].medium->proportional(unusedCoeffs) && !integ.backToFront &&
                                 !scene.slicePlane;  // the plane is a piece of the layered integrator
    if (scene.slicePlane) {
        if (integ.type != IntegratorType::Exact || integ.blend != Blend::Composite)
            throw UsageError("--slice-plane is drawn by the exact integrator's composite (no --integrator march, preintegrated, slices or --blend)");
        const SceneVolume& sv = scene.volumes.at(0);
        if (sv.density) {
            SlicePaint p;
            p.point = scene.slicePlane->point;
            p.normal = glm::normalize(scene.slicePlane->normal);
            p.opacity = scene.slicePlane->opacity;
            p.vol = sv.density;
            if (sv.medium.transfer) p.transfer = placedTransfer(*sv.medium.transfer, *sv.density);
            p.greyScale = 1.0 / std::max(1e-300, double(sv.density->tree.valueRange().hi));
            sv.density->densityBoundsWorld(integ.filter == Filter::Trilinear, p.lo, p.hi);
            plan.slice = p;
            x.push_back(std::string("slice plane: the first volume's value on it, ") +
                        (p.transfer ? "through the transfer function's colour" : "grey from 0 to its largest value") +
                        ", unlit, at opacity " + std::to_string(p.opacity) + ", inside the volume's box");
        }
    }
    const bool march = integ.type != IntegratorType::Exact;  // every fixed-step method
    for (size_t i = 0; i < nVolumes; ++i) {
        const SceneVolume& sv = scene.volumes[i];
        if (sv.medium.isosurfaces.empty() || sv.medium.transfer) continue;  // with a transfer function: its layer's surfaces
        if (nVolumes > 1) throw UsageError("--iso shows one volume's surfaces (the scene has " + std::to_string(nVolumes) + " volumes)");
        if (integ.blend != Blend::Composite) throw UsageError("--iso takes no --blend");
        if (march && integ.type != IntegratorType::March)
            throw UsageError("--iso takes --integrator exact, or march for the stepped search: not preintegrated or slices");
        if (march && integ.filter == Filter::Nearest) throw UsageError("--iso with --integrator march (the stepped search) needs --filter trilinear");
        plan.layers.clear();
        plan.emission = plan.scattering = plan.multipleScattering = plan.shadowCache = false;
        plan.isosurfaces = isovaluesInside(sv.medium.isosurfaces, sv.density, "", plan.warnings);
        if (plan.isosurfaces.empty() && sv.density) {
            plan.blank = "--iso: every isovalue lies outside the data's values (" + rangeText(*sv.density) + "): nothing is drawn";
            plan.warnings.clear();
        }
        DvrShading& sh = plan.shading;
        setShading(sh, sv.medium.shading, plan.lights);
        sh.on = true;
        x.clear();
        if (sv.density && sv.density->tree.hasDensity() && !plan.isosurfaces.empty()) {
            plan.kernel = RayKernel::Isosurface;
            plan.layers.push_back({sv.density, densityMedium(MediumCoeffs{}), "grid '" + sv.density->gridName + "'"});
            std::string vals;
            for (const IsoSurface& s : plan.isosurfaces) {
                char b[96];
                std::snprintf(b, sizeof b, "%s%g (opacity %g)", vals.empty() ? "" : ", ", s.value + sv.density->valueOffset, s.opacity);  // as given
                vals += b;
            }
            char b[300];
            std::snprintf(b, sizeof b, "Blinn-Phong (ambient %g, diffuse %g, specular %g, shininess %g) with %s",
                          sh.ambient, sh.diffuse, sh.specular, sh.shininess,
                          plan.lights.empty() ? "a headlight" : (std::to_string(plan.lights.size()) + " scene light(s)").c_str());
            x.push_back("isosurfaces: " + vals + ": each ray's crossings of the " +
                        (march ? "trilinear field by a stepped search (samples every " + std::to_string(integ.step) +
                                     " voxels, jittered, the secant between two samples on opposite sides)"
                         : integ.filter == Filter::Trilinear ? std::string("trilinear field, the cubic's exact roots per cell")
                                                             : std::string("nearest field, at the voxel faces")) +
                        ", passing over every node whose value range holds no isovalue; normals from the " +
                        (integ.filter == Filter::Nearest ? "crossed faces"
                         : sh.smoothNormals               ? "voxels' central differences, interpolated (smooth)"
                                                          : "interpolant's exact gradient") + "; shaded " + b +
                        (plan.lights.empty() ? std::string() : "; exact shadow rays through the surfaces to every light"));
        } else {
            plan.kernel = RayKernel::Background;
            x.push_back(std::string("isosurfaces: ") + (plan.isosurfaces.empty() ? "no isovalue inside the data's values" : "the grid is empty") +
                        ": the background");
        }
        return plan;
    }
    if (integ.blend != Blend::Composite) {
        const char* what = integ.blend == Blend::Maximum ? "maximum intensity projection, the largest value along each ray"
                           : integ.blend == Blend::Minimum ? "minimum intensity projection, the smallest value of the data each ray crosses"
                                                           : "average intensity, the mean value over the data each ray crosses";
        if (nVolumes > 1) throw UsageError("--blend projects one volume (the scene has " + std::to_string(nVolumes) + ")");
        if (march) throw UsageError("--blend max, min and average are exact: they take no --integrator march, preintegrated or slices");
        plan.layers.clear();
        plan.emission = plan.scattering = plan.multipleScattering = plan.shadowCache = false;
        const SceneVolume& sv = scene.volumes.at(0);
        if (sv.density && sv.density->tree.hasDensity()) {
            plan.kernel = RayKernel::Projection;
            plan.layers.push_back({sv.density, densityMedium(MediumCoeffs{}), "grid '" + sv.density->gridName + "'"});
            plan.projection.blend = integ.blend;
            if (sv.medium.transfer) plan.projection.transfer = placedTransfer(*sv.medium.transfer, *sv.density);
            plan.projection.scale = 1.0 / std::max(1e-300, double(sv.density->tree.valueRange().hi));
        } else {
            plan.kernel = RayKernel::Background;
        }
        x.clear();
        x.push_back(std::string("blend: ") + what +
                    (plan.kernel == RayKernel::Projection
                         ? std::string(": exact (in trilinear cells the cubic's extremes, or its integral)") +
                               (integ.blend == Blend::Average ? "" : ", passing over every node whose range cannot change it") + "; " +
                               (plan.projection.transfer ? "colour and opacity from the transfer function at that value"
                                                         : "opaque grey, the value over the grid's largest")
                         : std::string(" of an empty grid: the background")));
        return plan;
    }
    const char* method = integ.type == IntegratorType::PreIntegrated ? "--integrator preintegrated" : "--integrator slices";
    if ((integ.type == IntegratorType::PreIntegrated || integ.type == IntegratorType::Slices) && !plan.layers.empty()) {
        if (plan.scattering || plan.multipleScattering)
            throw UsageError(std::string(method) + " integrates emission and absorption only: the scene has light to scatter (use --integrator exact or march)");
        if (integ.type == IntegratorType::PreIntegrated && plan.shading.on)
            throw UsageError(std::string(method) + " reads colours from its table: it takes no --shade (use exact, march or slices)");
        if (integ.type == IntegratorType::PreIntegrated && plan.layers.size() != 1)
            throw UsageError(std::string(method) + " reads one grid's table: the scene has " + std::to_string(plan.layers.size()) + " layers");
    }
    if (plan.layers.empty()) plan.kernel = RayKernel::Background;
    else if (integ.type == IntegratorType::PreIntegrated) plan.kernel = RayKernel::PreIntegrated;
    else if (integ.type == IntegratorType::Slices) plan.kernel = RayKernel::Slices;
    else if (march) plan.kernel = oneProportional && !plan.scattering && !plan.multipleScattering ? RayKernel::March : RayKernel::LayeredMarch;
    else plan.kernel = oneProportional ? RayKernel::ClosedForm : RayKernel::Layered;
    if (moving) {
        plan.kernel = RayKernel::MotionMarch;
        for (const Layer& l : plan.layers) plan.velocities.push_back(l.velocity);
    }

    for (size_t i = 0; i < plan.layers.size(); ++i)
        x.push_back("layer[" + std::to_string(i) + "]: " + plan.layers[i].name + ": " + plan.layers[i].medium->describe());
    const std::string filter = integ.filter == Filter::Trilinear ? "trilinear" : "nearest";
    switch (plan.kernel) {
    case RayKernel::Background:
    case RayKernel::Projection:
    case RayKernel::Isosurface: break;  // planned above
    case RayKernel::ClosedForm:
        x.push_back("volume: on, exact integrator, " + filter + " filter: closed form per cell (one layer, extinction and emission proportional to density)");
        break;
    case RayKernel::Layered:
        x.push_back("volume: on, exact integrator, " + filter + " filter: layered (" + std::to_string(plan.layers.size()) +
                    " layers cut where any layer's segments end or a transfer function's control value is crossed; optical depth exact, emission from grids and transfer functions by 3-point Gauss-Legendre per piece)");
        break;
    case RayKernel::March:
        x.push_back("volume: on, march integrator, " + filter + " filter, step " + std::to_string(integ.step) + " voxels (one layer)");
        break;
    case RayKernel::PreIntegrated:
        x.push_back("volume: on, pre-integrated integrator, " + filter + " filter: segments of " + std::to_string(integ.step) +
                    " voxels, each read from a " + std::to_string(integ.tableSize) + "x" + std::to_string(integ.tableSize) +
                    " table over (front value, back value) that assumes the value linear along the segment");
        break;
    case RayKernel::Slices:
        x.push_back("volume: on, object order, " + filter + " filter: view-aligned slices every " + std::to_string(integ.step) +
                    " voxels of the finest of " + std::to_string(plan.layers.size()) +
                    " layer(s), every provider sampled on each slice, composited into the image back to front");
        break;
    case RayKernel::MotionMarch:
        x.push_back("volume: on, motion-blurred march (velocity grids move the data, which no cell's closed form follows), " + filter +
                    " filter, step " + std::to_string(integ.step) + " voxels of the finest of " + std::to_string(plan.layers.size()) +
                    " layer(s) over each ray's crossing of the boxes grown by the farthest motion, every layer read at its moved point" +
                    (plan.scattering ? ", in-scattered light per sample from the moved point" : ""));
        break;
    case RayKernel::LayeredMarch:
        x.push_back("volume: on, march integrator, " + filter + " filter, step " + std::to_string(integ.step) + " voxels of the finest of " +
                    std::to_string(plan.layers.size()) + " layers, every provider sampled at each step" +
                    (plan.scattering ? ", in-scattered light per sample" : ""));
        break;
    }
    if (integ.backToFront && plan.kernel != RayKernel::Background && plan.kernel != RayKernel::Slices)
        x.push_back("order: back to front: every piece of a ray kept and composited from the far end (no early termination)");
    x.insert(x.end(), perVolume.begin(), perVolume.end());
    if (plan.multipleScattering)
        x.push_back("multiple scattering: on (" + std::to_string(integ.bounces) + " bounces, " + std::to_string(integ.spp) +
                    " samples per pixel): delta-tracked random walks with majorants from the providers' bounds per node, "
                    "next-event estimation to every light and the environment");
    else
        x.push_back(std::string("multiple scattering: off (") +
                    (integ.bounces == 0 ? "--bounces 0" : !scatters ? "sigma_s is 0 or no density" : "no light") +
                    "): no random walks");
    const std::string shadows =
        plan.shadowCache ? "lights from a transmittance cache per absorbing layer" +
                               (integ.shadowCacheStride > 1 ? " at every " + std::to_string(integ.shadowCacheStride) + "th voxel" : std::string()) +
                               std::string(integ.shadowCacheBuild == CacheBuild::Sweep ? ", directional ones built by a sweep along the light"
                                                                                      : ", built by exact rays") +
                               ", point lights' by exact rays from every lattice point"
        : integ.shadowStep > 0 ? "shadow rays marched at " + std::to_string(integ.shadowStep) + " voxels"
                               : std::string("exact shadow rays");
    if (plan.multipleScattering)
        x.push_back("single scattering: part of the random walks (" + shadows + ")");
    else if (plan.scattering && march)
        x.push_back("single scattering: on (" + std::to_string(plan.lights.size()) + " light" + (plan.lights.size() == 1 ? "" : "s") +
                    "): the source at each march sample, " + shadows);
    else if (plan.scattering)
        x.push_back("single scattering: on (" + std::to_string(plan.lights.size()) + " light" + (plan.lights.size() == 1 ? "" : "s") +
                    "): in-scattering per cell exact in the camera's optical depth, the light's source exponential "
                    "between shadow rays, halved where it is not (to 1e-3 in its log), " + shadows);
    else
        x.push_back(std::string("single scattering: off (") +
                    (!scatters ? "sigma_s is 0 or no density" : "no directional or point light delivers light") +
                    "): no shadow rays");
    x.push_back(positive(plan.environment)
                    ? "environment: on (" + rgb(plan.environment) + "): seen behind the volume" +
                          (plan.multipleScattering ? ", and scattered by the random walks"
                                                   : "; light scattered from it needs --bounces 1 or more")
                    : "environment: off (none): the film background is seen behind the volume");
    if (unused) x.push_back("lights: " + std::to_string(unused) + " with zero colour or intensity ignored");
    if (plan.surfaces) {
        const Surfaces& s = *plan.surfaces;
        int holdouts = 0;
        for (const SurfaceMaterial& m : s.materials) holdouts += m.holdout;
        x.push_back("surfaces: " + std::to_string(s.meshes()) + " mesh(es), " + std::to_string(s.triangles()) +
                    " triangles, traced with Embree 3: each camera ray's volume integral ends exactly at its first hit; "
                    "diffuse + normalised Blinn-Phong, lit by " + std::to_string(plan.lights.size()) +
                    " light(s) through the volumes (exact shadow rays) and the surfaces, plus the environment unoccluded" +
                    (holdouts ? "; " + std::to_string(holdouts) + " holdout(s): what they hide shows neither colour nor alpha" : std::string()));
        if (plan.scattering)
            x.push_back("surfaces' shadows on the volumes: an Embree occlusion ray per in-scattering point, except in a cache's cells "
                        "whose leaf, swept towards the light, meets no mesh's box (nothing can block them)");
    }
    return plan;
}

Image renderFrame(const Camera& camera, const LoadedScene& scene, const FilmDesc& film, const RenderOptions& opts,
                  RenderStats& stats)
{
    return renderFrame(camera, makePlan(scene), film, opts, stats);
}

LayeredContext frameContext(const RenderPlan& plan)
{
    const IntegratorDesc& integ = plan.integrator;
    LayeredContext lc;
    lc.lights = plan.lights;
    lc.filter = integ.filter;
    lc.threshold = integ.threshold;
    lc.backToFront = integ.backToFront;
    lc.shading = plan.shading;
    lc.slice = plan.slice ? &*plan.slice : nullptr;
    for (const Layer& layer : plan.layers) {
        RayContext c = layerContext(layer, integ.filter, integ.threshold);
        c.shadowStep = integ.shadowStep;
        c.globalMajorant = integ.globalMajorant;
        c.lights = plan.lights;
        c.occluders = plan.surfaces.get();
        lc.layers.push_back(c);
    }
    return lc;
}

Image renderFrame(const Camera& camera, const RenderPlan& plan, const FilmDesc& film, const RenderOptions& opts,
                  RenderStats& stats)
{
    const IntegratorDesc& integ = plan.integrator;
    LayeredContext lc = frameContext(plan);
    // One transmittance cache per light and absorbing layer, kept in the plan's store for its later frames
    // (a plan made by hand, without one, keeps them for this frame).
    ShadowCacheStore frameStore;
    if (plan.shadowCache) {
        auto cacheStart = std::chrono::steady_clock::now();
        WalkCounters built;
        ShadowCacheStore& store = plan.shadowCaches ? *plan.shadowCaches : frameStore;
        bool builtAny = false;
        std::lock_guard<std::mutex> lock(store.mutex);
        for (RayContext& c : lc.layers) {
            if (!c.medium->absorbs() || !c.proportional) continue;  // the cache stores density integrals
            for (Light& l : c.lights) {
                const bool directional = l.type == Light::Type::Directional;
                const glm::dvec3 where = directional ? l.direction : l.position;
                const ShadowCache* found = nullptr;
                for (const ShadowCacheStore::Entry& e : store.entries)
                    if (e.vol == c.vol && e.occluders == c.occluders && e.filter == c.filter && e.directional == directional && e.where == where &&
                        e.stride == integ.shadowCacheStride && e.build == integ.shadowCacheBuild)
                        found = e.cache.get();
                if (!found) {
                    builtAny = true;
                    auto made = std::make_unique<ShadowCache>(c, l, integ.shadowCacheStride, integ.shadowCacheBuild, built);
                    found = made.get();
                    store.entries.push_back({c.vol, c.occluders, c.filter, directional, where, integ.shadowCacheStride, integ.shadowCacheBuild,
                                             std::move(made)});
                }
                l.cache = found;
            }
        }
        stats.cacheRays += built.shadowRays;
        if (builtAny) stats.cacheSeconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - cacheStart).count();
    }
    const auto [y0, y1] = opts.rows(camera.height);
    if (plan.kernel == RayKernel::Slices && !film.aovs.empty())
        throw UsageError("--aov: the layers come from camera rays; --integrator slices composites in object order (use exact or march)");
    if (plan.kernel == RayKernel::Slices) {  // object order: the whole frame, then the rows asked for
        Image whole = renderSlices(camera, plan, film, opts, stats);
        return y0 == 0 && y1 == camera.height ? whole : cropRows(whole, y0, y1);
    }
    const size_t nPixels = size_t(camera.width) * size_t(std::max(0, y1 - y0));
    AovFrame aov(film.aovs, nPixels);
    const RayContext* one = lc.layers.size() == 1 ? &lc.layers[0] : nullptr;
    // Pre-integration: segments of a fixed world length, `step` of the layer's smallest voxel side.
    std::unique_ptr<PreIntegrationTable> table;
    double tableSeconds = 0.0;  // part of the frame's time, like the caches'
    if (plan.kernel == RayKernel::PreIntegrated) {
        const auto tableStart = std::chrono::steady_clock::now();
        const Volume& v = *one->vol;
        const double voxel = std::min(v.voxelSize.x, std::min(v.voxelSize.y, v.voxelSize.z));
        table = std::make_unique<PreIntegrationTable>(*one->medium, v.tree.valueRange().hi, integ.step * voxel, integ.tableSize);
        tableSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - tableStart).count();
    }
    const bool singleScatter = plan.scattering && !plan.multipleScattering;
    const ExactKernel kernel = plan.kernel == RayKernel::ClosedForm
                                   ? chooseExactKernel(plan.emission, singleScatter, plan.colored)
                                   : nullptr;
    // The same ray without in-scattering (the emission AOV).
    const ExactKernel unlitKernel = plan.kernel == RayKernel::ClosedForm ? chooseExactKernel(plan.emission, false, false) : nullptr;
    const double inf = std::numeric_limits<double>::infinity();
    // Emission, transmittance and (without random walks) single scattering along one camera ray, up to tmax.
    auto camera1 = [&](const glm::dvec3& o, const glm::dvec3& d, bool scatter, double jitter, double tmax, double dt,
                       WalkCounters& counters) {
        switch (plan.kernel) {
        case RayKernel::Background: return RayResult{};
        case RayKernel::ClosedForm: return (scatter ? kernel : unlitKernel)(*one, o, d, 0.0, tmax, counters);
        case RayKernel::Layered: return traceLayers(lc, o, d, scatter, counters, tmax);
        case RayKernel::March:
            return integrateMarch(*one->vol, integ.filter, one->m, o, d, 0.0, tmax, integ.threshold, integ.step, jitter, counters);
        case RayKernel::LayeredMarch: return marchLayers(lc, o, d, integ.step, jitter, scatter, counters, tmax);
        case RayKernel::Projection: return projectRay(*one->vol, integ.filter, plan.projection, o, d, counters);
        case RayKernel::PreIntegrated: return preintegratedMarch(lc, *table, o, d, jitter, counters);
        case RayKernel::MotionMarch:
            return marchMoving(lc, plan.velocities, o, d, integ.step, jitter, dt, scatter, counters, tmax);
        case RayKernel::Slices: break;  // object order: renderSlices
        case RayKernel::Isosurface: break;  // with its layers, below
        }
        return RayResult{};
    };
    // Multiple scattering: spp stratified samples per pixel; each takes the emission and the transmittance
    // from the camera kernel and the scattered light from one random walk.
    bool grey = true;
    glm::dvec3 albedo(0.0);  // the absorbing layers' mean sigma_s / sigma_t (the albedo AOV of the volumes)
    int absorbing = 0;
    for (const RayContext& c : lc.layers) {
        if (!c.medium->absorbs()) continue;
        const glm::dvec3 &t = c.m.sigmaT, &s = c.m.sigmaS;
        grey = grey && t.x == t.y && t.x == t.z && s.x == s.y && s.x == s.z;
        if (c.proportional) albedo += glm::dvec3(t.x > 0 ? s.x / t.x : 0.0, t.y > 0 ? s.y / t.y : 0.0, t.z > 0 ? s.z / t.z : 0.0);
        ++absorbing;
    }
    if (absorbing) albedo /= double(absorbing);
    WalkSettings walk;
    walk.bounces = integ.bounces;
    walk.environment = plan.environment;
    const Surfaces* surfaces = plan.surfaces.get();
    LayeredContext exactLc = lc;  // the depth AOV's transmittance: exact shadow-style rays
    for (RayContext& c : exactLc.layers) c.shadowStep = 0.0;
    // One camera ray: the volumes up to the first surface, then the surface (its radiance, or a holdout);
    // with `rng`, one random walk. Adds its share to the AOVs in `a`.
    auto trace = [&](const glm::dvec3& o, const glm::dvec3& d, bool scatter, double jitter, Rng* rng, WalkCounters& counters,
                     AovSample* a, double dt) {
        MeshHit hit;
        if (surfaces) hit = surfaces->intersect(o, d, 0.0, inf);
        RayResult r = camera1(o, d, scatter, jitter, hit.t, dt, counters);
        if (a) {
            if (scatter && plan.emission && (aov.emission || aov.direct)) {
                const RayResult e = camera1(o, d, false, jitter, hit.t, dt, counters);
                a->emission += e.L;
                a->direct += r.L - e.L;
            } else if (scatter) {
                a->direct += r.L;
            } else {
                a->emission += r.L;
            }
        }
        if (rng) {
            WalkSettings ws = walk;
            ws.channel = grey ? -1 : int(rng->next() % 3u);
            glm::dvec3 first(0.0);
            const glm::dvec3 w = walkRadiance(lc, ws, o, d, *rng, counters, a ? &first : nullptr);
            r.L += w;
            if (a) {
                a->direct += first;
                a->indirect += w - first;
            }
        }
        if (a) {
            a->T += r.T;
            a->albedo += (1.0 - r.T) * albedo;
        }
        if (std::isfinite(hit.t)) {
            const SurfaceMaterial& m = surfaces->materials[size_t(hit.material)];
            if (m.holdout) {
                r.H += r.T;
            } else {
                const glm::dvec3 S = r.T * meshRadiance(*surfaces, hit, lc, o + hit.t * d, d, plan.environment, counters);
                r.L += S;
                if (a) {
                    a->direct += S;
                    a->albedo += r.T * m.color;
                }
            }
            r.T = glm::dvec3(0.0);
        }
        return r;
    };
    Image img = renderTiles(camera.width, camera.height, plan.environment, film, opts, stats,
                            [&](int x, int y, WalkCounters& counters) {
        const bool marched = plan.kernel == RayKernel::March || plan.kernel == RayKernel::LayeredMarch ||
                             plan.kernel == RayKernel::PreIntegrated || plan.kernel == RayKernel::MotionMarch;
        const double jitter = marched ? pixelJitter(integ.seed, x, y) : 0.0;
        const size_t i = size_t(y - y0) * size_t(camera.width) + size_t(x);
        const uint64_t before = counters.cells + counters.samples;
        AovSample sum;
        AovSample* a = aov.averaged() ? &sum : nullptr;
        RayResult res;
        glm::dvec3 o, d;
        camera.ray(x + 0.5, y + 0.5, o, d);
        IsoHit iso;
        if (plan.multipleScattering) {
            res = stratifiedPixel(camera, integ, x, y, [&](const glm::dvec3& so, const glm::dvec3& sd, Rng& rng) {
                return trace(so, sd, false, jitter, &rng, counters, a, 0.0);
            });
            if (a) sum.scale(1.0 / integ.spp);
        } else if (plan.kernel == RayKernel::Isosurface) {
            const Volume& v = *one->vol;
            const double step = integ.type == IntegratorType::March
                                    ? integ.step * std::min(v.voxelSize.x, std::min(v.voxelSize.y, v.voxelSize.z))
                                    : 0.0;
            res = traceIsosurfaces(v, integ.filter, plan.isosurfaces, plan.shading, o, d, integ.threshold, counters, &iso, step,
                                   pixelJitter(integ.seed, x, y));
            if (a) {
                sum.T = res.T;
                sum.direct = res.L;
            }
        } else if (plan.motionBlur) {
            // Times stratified over the shutter, shifted per pixel (one shift for all strata); each sample
            // with the camera and the volumes at its time.
            const MotionBlurDesc& mb = *plan.motionBlur;
            const double shift = pixelJitter(integ.seed ^ 0x6d6f74696f6eull, x, y);
            res.T = glm::dvec3(0.0);
            for (int s = 0; s < mb.samples; ++s) {
                const double tf = mb.open + (s + shift) / mb.samples * (mb.close - mb.open);  // frames
                glm::dvec3 so = o, sd = d;
                if (opts.cameraAt) opts.cameraAt(tf).ray(x + 0.5, y + 0.5, so, sd);
                const RayResult r = trace(so, sd, singleScatter, jitter, nullptr, counters, a, tf / mb.fps);
                res.L += r.L;
                res.T += r.T;
                res.H += r.H;
            }
            res.L /= double(mb.samples);
            res.T /= double(mb.samples);
            res.H /= double(mb.samples);
            if (a) sum.scale(1.0 / mb.samples);
        } else {
            res = trace(o, d, singleScatter, jitter, nullptr, counters, a, 0.0);
        }
        if (!aov.empty()) {
            // Depth, normal and position from the pixel's centre ray.
            double t = inf;
            glm::dvec3 normal(0.0);
            if (plan.kernel == RayKernel::Isosurface) {
                t = iso.t;
                normal = iso.normal;
            } else if (aov.depth || aov.normal || aov.position) {
                MeshHit hit;
                if (surfaces) hit = surfaces->intersect(o, d, 0.0, inf);
                t = volumeDepth(exactLc, o, d, hit.t, counters);
                if (std::isfinite(hit.t) && t >= hit.t) normal = hit.normal;
            }
            aov.store(i, sum, t, t * glm::dot(d, camera.forward()), o + t * d, normal, double(counters.cells + counters.samples - before));
        }
        return res;
    });
    stats.seconds += stats.cacheSeconds + tableSeconds;
    img.channels = aov.take();
    return img;
}

Image cropRows(const Image& frame, int y0, int y1)
{
    Image part(frame.width, y1 - y0);
    part.displayWidth = frame.width;
    part.displayHeight = frame.height;
    part.originY = y0;
    const size_t row = size_t(frame.width);
    std::copy(frame.rgba.begin() + ptrdiff_t(4 * row * size_t(y0)), frame.rgba.begin() + ptrdiff_t(4 * row * size_t(y1)), part.rgba.begin());
    for (const ImageChannel& c : frame.channels)
        part.channels.push_back({c.name, std::vector<float>(c.values.begin() + ptrdiff_t(row * size_t(y0)), c.values.begin() + ptrdiff_t(row * size_t(y1)))});
    part.attributes = frame.attributes;
    part.worldToCamera = frame.worldToCamera;
    return part;
}

RayResult stratifiedPixel(const Camera& camera, const IntegratorDesc& integ, int x, int y, const SampleFn& sample)
{
    const int spp = integ.spp, n = int(std::ceil(std::sqrt(double(spp))));
    const double rows = std::ceil(double(spp) / n);
    RayResult sum;
    sum.T = glm::dvec3(0.0);
    for (int s = 0; s < spp; ++s) {
        Rng rng(integ.seed, (uint64_t(uint32_t(y)) << 32 | uint32_t(x)) * 4096u + uint64_t(s));
        double jx = (s % n + rng.uniform()) / n, jy = (s / n + rng.uniform()) / rows;
        glm::dvec3 o, d;
        camera.ray(x + jx, y + jy, o, d);
        RayResult r = sample(o, d, rng);
        sum.L += r.L;
        sum.T += r.T;
        sum.H += r.H;
    }
    sum.L /= double(spp);
    sum.T /= double(spp);
    sum.H /= double(spp);
    return sum;
}

Image renderTiles(int width, int height, const glm::dvec3& environment, const FilmDesc& film, const RenderOptions& opts,
                  RenderStats& stats, const PixelFn& pixel)
{
    auto start = std::chrono::steady_clock::now();
    const auto [y0, y1] = opts.rows(height);
    Image img(width, std::max(0, y1 - y0));
    if (y0 != 0 || y1 != height) {
        img.displayWidth = width;
        img.displayHeight = height;
        img.originY = y0;
    }
    const glm::dvec4& bg = film.background;
    const int tile = 16;
    const int tilesX = (width + tile - 1) / tile, tileY0 = y0 / tile, tilesY = (y1 + tile - 1) / tile;
    Progress progress("rendering", long(tilesX) * std::max(0, tilesY - tileY0), opts.progress);
    const int step = std::max(1, opts.pixelStep);
    WalkCounters total;
    std::mutex totalMutex;
    auto body = [&](const tbb::blocked_range2d<int>& r) {
        WalkCounters counters;
        for (int ty = r.rows().begin(); ty < r.rows().end(); ++ty) {
            for (int tx = r.cols().begin(); tx < r.cols().end(); ++tx) {
                for (int y = std::max(y0, ty * tile); y < std::min(y1, (ty + 1) * tile); ++y) {
                    if (step > 1 && y % step != step / 2) continue;
                    for (int x = tx * tile; x < std::min(width, (tx + 1) * tile); ++x) {
                        if (step > 1 && x % step != step / 2) continue;
                        RayResult res = pixel(x, y, counters);
                        float* p = img.pixel(x, y - y0);
                        // What a holdout hides (H) shows neither the background nor alpha.
                        const double tAvg = (res.T.x + res.T.y + res.T.z) / 3.0, hAvg = (res.H.x + res.H.y + res.H.z) / 3.0;
                        for (int c = 0; c < 3; ++c) p[c] = float(res.L[c] + res.T[c] * (environment[c] + bg[c] * bg.w));
                        p[3] = float(1.0 - tAvg - hAvg + tAvg * bg.w);
                    }
                }
                progress.advance();
            }
        }
        std::lock_guard<std::mutex> lock(totalMutex);
        total.add(counters);
    };
    const auto pixelStart = std::chrono::steady_clock::now();
    tbb::task_arena arena(opts.threads > 0 ? opts.threads : tbb::task_arena::automatic);
    if (y1 > y0) arena.execute([&] { tbb::parallel_for(tbb::blocked_range2d<int>(tileY0, tilesY, 1, 0, tilesX, 1), body); });
    stats.pixelSeconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - pixelStart).count();
    progress.finish();
    stats.rays += step > 1 ? uint64_t((width - step / 2 + step - 1) / step) * uint64_t((height - step / 2 + step - 1) / step)
                           : uint64_t(width) * uint64_t(std::max(0, y1 - y0));
    stats.cells += total.cells;
    stats.nodes += total.nodes;
    stats.samples += total.samples;
    stats.shadowRays += total.shadowRays;
    stats.inscatter += total.inscatter;
    stats.cacheLookups += total.cacheLookups;
    stats.emissionLookups += total.emissionLookups;
    stats.colorLookups += total.colorLookups;
    stats.inscatterLimited += total.inscatterLimited;
    stats.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return img;
}

} // namespace brume
