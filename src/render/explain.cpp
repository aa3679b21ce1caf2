// The plan's explanation (--explain, the EXR header's brume/plan), written from the finished plan and the
// facts its decisions found: one line per effect, on or off, and why.
#include "plan_parts.h"
#include "describe.h"
#include "brume/render/motion.h"
#include "brume/render/surfaces.h"

#include <cstdio>

namespace brume {

namespace {

std::string shadingLine(const DvrShading& sh, double gradientScale, size_t lights, Filter filter)
{
    char b[300];
    std::snprintf(b, sizeof b,
                  "shading: Blinn-Phong (ambient %g, diffuse %g, specular %g, shininess %g) with %s, normal from the %s "
                  "gradient, full at |grad| >= %g per world unit and blended towards unshaded below",
                  sh.ambient, sh.diffuse, sh.specular, sh.shininess,
                  lights == 0 ? "a headlight" : (std::to_string(lights) + " scene light(s)").c_str(),
                  filter == Filter::Nearest ? "voxels' central-difference"
                  : sh.smoothNormals        ? "smooth (voxels' central differences interpolated)"
                                            : "trilinear interpolant's exact",
                  gradientScale);
    return b;
}

// One volume's lines: its transfer function, emission, colour and motion.
void explainVolume(const SceneVolume& sv, const VolumeFacts& f, const RenderPlan& plan, bool motionBlur, std::vector<std::string>& out)
{
    const MediumDesc& md = sv.medium;
    const std::string& tag = f.tag;
    if (f.placed) {
        const double offset = sv.density->valueOffset;
        if (f.preClassifiedColours >= 0)
            out.push_back(tag + "classification: pre (the transfer function applied at the voxels; extinction and associated colour "
                          "interpolated, " + std::to_string(f.preClassifiedColours) + " colour grid(s) beside the extinction grid)");
        if (f.isosurfaces) {
            std::string vals;
            for (const IsoSurface& s : *f.isosurfaces) {
                char b[40];
                std::snprintf(b, sizeof b, "%s%g", vals.empty() ? "" : ", ", s.value + offset);  // as given
                vals += b;
            }
            out.push_back(tag + "isosurfaces inside the transfer function: " + vals +
                          ": the ray is cut where the value crosses them (the cubic's roots) and each is composited there, "
                          "Blinn-Phong with the scene's lights (exact shadow rays through the volumes and the surfaces) "
                          "or a headlight");
        }
        if (f.gradientOpacity) out.push_back(tag + "gradient opacity: extinction and colour times a factor of |grad| at each sample");
        if (f.shaded) out.push_back(tag + shadingLine(plan.shading, f.gradientScale, plan.lights.size(), plan.integrator.filter));
        if (md.transfer->relative) {
            char buf[200];
            std::snprintf(buf, sizeof buf, "colormap range: %g to %g (%s)", f.placed->points.front().value + offset,
                          f.placed->points.back().value + offset, md.transfer->rangeGiven ? "--tf-range" : "the data's value range");
            out.push_back(tag + buf);
        }
        out.push_back(tag + "transfer function: colour and opacity from the value (sigma_a, sigma_s, emission and "
                      "density_scale unused); optical depth exact per cubic piece between control values, emission "
                      "by 3-point Gauss-Legendre per piece, halved while its depth exceeds 0.6 (below 2.3e-8 relative where the colour is "
                      "linear over the piece; colour-only kinks, a colormap's 256 entries, are not cut: up to about 3e-3)");
    }
    if (!f.density)
        out.push_back(tag + "volume: off (no density, or density_scale 0): " + (f.fromGrids ? "only its grids' emission is seen" : "every ray sees the background"));
    if (f.fromGrids)
        out.push_back(tag + "emission: from the grids (emission proportional to density is off), 3-point Gauss-Legendre per piece against the exact transmittance");
    else if (f.placed)
        out.push_back(tag + "emission: the transfer function's associated colour C(v) kappa(v)");
    else
        out.push_back(tag + (f.density && positive(f.emission) ? "emission: on (emission " + rgb(md.emission) + ", proportional to density)"
                                                              : std::string("emission: off (") + (f.density ? "emission is 0" : "no density") + "): no emission terms"));
    if (!md.colorGrid.empty())
        out.push_back(tag + "colour: sigma_s multiplied by vec3 grid '" + md.colorGrid + "'" + (f.colored ? "" : " (unused: nothing scatters)"));
    if (!md.velocityGrid.empty() && motionBlur)
        out.push_back(tag + "motion: its layers move with vec3 grid '" + md.velocityGrid + "' (largest speed " +
                      std::to_string(sv.velocity->maxSpeed()) + " world units per second)");
}

std::string kernelLine(const RenderPlan& plan)
{
    const IntegratorDesc& integ = plan.integrator;
    const std::string filter = integ.filter == Filter::Trilinear ? "trilinear" : "nearest";
    const std::string layers = std::to_string(plan.layers.size());
    switch (plan.kernel) {
    case RayKernel::Background:
    case RayKernel::Projection:
    case RayKernel::Isosurface: return "";
    case RayKernel::ClosedForm:
        return "volume: on, exact integrator, " + filter + " filter: closed form per cell (one layer, extinction and emission proportional to density)";
    case RayKernel::Layered:
        return "volume: on, exact integrator, " + filter + " filter: layered (" + layers +
               " layers cut where any layer's segments end or a transfer function's control value is crossed; optical depth exact, emission from grids and transfer functions by 3-point Gauss-Legendre per piece)";
    case RayKernel::March:
        return "volume: on, march integrator, " + filter + " filter, step " + std::to_string(integ.step) + " voxels (one layer)";
    case RayKernel::PreIntegrated:
        return "volume: on, pre-integrated integrator, " + filter + " filter: segments of " + std::to_string(integ.step) +
               " voxels, each read from a " + std::to_string(integ.tableSize) + "x" + std::to_string(integ.tableSize) +
               " table over (front value, back value) that assumes the value linear along the segment";
    case RayKernel::Slices:
        return "volume: on, object order, " + filter + " filter: view-aligned slices every " + std::to_string(integ.step) +
               " voxels of the finest of " + layers + " layer(s), every provider sampled on each slice, composited into the image back to front";
    case RayKernel::MotionMarch:
        return "volume: on, motion-blurred march (velocity grids move the data, which no cell's closed form follows), " + filter +
               " filter, step " + std::to_string(integ.step) + " voxels of the finest of " + layers +
               " layer(s) over each ray's crossing of the boxes grown by the farthest motion, every layer read at its moved point" +
               (plan.scattering ? ", in-scattered light per sample from the moved point" : "");
    case RayKernel::LayeredMarch:
        return "volume: on, march integrator, " + filter + " filter, step " + std::to_string(integ.step) + " voxels of the finest of " +
               layers + " layers, every provider sampled at each step" + (plan.scattering ? ", in-scattered light per sample" : "");
    }
    return "";
}

} // namespace

std::vector<std::string> explainComposite(const LoadedScene& scene, const RenderPlan& plan, const PlanFacts& facts)
{
    const IntegratorDesc& integ = plan.integrator;
    std::vector<std::string> x;
    const size_t nVolumes = scene.volumes.size();
    if (nVolumes > 1) x.push_back("volumes: " + std::to_string(nVolumes) + ", each walked with its own DDA, composited exactly over the merged intervals");
    if (plan.motionBlur) {
        const MotionBlurDesc& mb = *plan.motionBlur;
        char b[300];
        std::snprintf(b, sizeof b,
                      "motion blur: %d samples per pixel over the shutter [%g, %g] frames at %g fps (stratified, shifted per pixel); "
                      "%s; the camera moves along its keys where it has them",
                      mb.samples, mb.open, mb.close, mb.fps,
                      facts.moving ? "layers with a velocity grid are read at x - v(x) dt" : "no velocity grid: nothing in the volume moves");
        x.push_back(b);
    }
    if (plan.slice)
        x.push_back(std::string("slice plane: the first volume's value on it, ") +
                    (plan.slice->transfer ? "through the transfer function's colour" : "grey from 0 to its largest value") +
                    ", unlit, at opacity " + std::to_string(plan.slice->opacity) + ", inside the volume's box");
    for (size_t i = 0; i < plan.layers.size(); ++i)
        x.push_back("layer[" + std::to_string(i) + "]: " + plan.layers[i].name + ": " + plan.layers[i].medium->describe());
    if (const std::string k = kernelLine(plan); !k.empty()) x.push_back(k);
    if (integ.backToFront && plan.kernel != RayKernel::Background && plan.kernel != RayKernel::Slices)
        x.push_back("order: back to front: every piece of a ray kept and composited from the far end (no early termination)");
    for (size_t i = 0; i < nVolumes; ++i) explainVolume(scene.volumes[i], facts.volumes[i], plan, bool(scene.motionBlur), x);
    if (plan.multipleScattering)
        x.push_back("multiple scattering: on (" + std::to_string(integ.bounces) + " bounces, " + std::to_string(integ.spp) +
                    " samples per pixel): delta-tracked random walks with majorants from the providers' bounds per node, "
                    "next-event estimation to every light and the environment");
    else
        x.push_back(std::string("multiple scattering: off (") +
                    (integ.bounces == 0 ? "--bounces 0" : !facts.scatters ? "sigma_s is 0 or no density" : "no light") +
                    "): no random walks");
    const bool march = integ.type != IntegratorType::Exact;
    const std::string shadows =
        plan.shadowCache ? "lights from a transmittance cache per absorbing layer" +
                               (integ.shadowCacheStride > 1 ? " at every " + std::to_string(integ.shadowCacheStride) + "th voxel" : std::string()) +
                               std::string(integ.shadowCacheBuild == CacheBuild::Sweep ? ", directional ones built by a sweep along the light"
                                                                                      : ", built by exact rays") +
                               ", point lights' by exact rays from every lattice point"
        : integ.shadowStep > 0 ? "shadow rays marched at " + std::to_string(integ.shadowStep) + " voxels"
                               : std::string("exact shadow rays");
    const std::string lights = std::to_string(plan.lights.size()) + " light" + (plan.lights.size() == 1 ? "" : "s");
    if (plan.multipleScattering)
        x.push_back("single scattering: part of the random walks (" + shadows + ")");
    else if (plan.scattering && march)
        x.push_back("single scattering: on (" + lights + "): the source at each march sample, " + shadows);
    else if (plan.scattering)
        x.push_back("single scattering: on (" + lights + "): in-scattering per cell exact in the camera's optical depth, the light's source exponential "
                    "between shadow rays, halved where it is not (to 1e-3 in its log), " + shadows);
    else
        x.push_back(std::string("single scattering: off (") +
                    (!facts.scatters ? "sigma_s is 0 or no density" : "no directional or point light delivers light") + "): no shadow rays");
    x.push_back(positive(plan.environment)
                    ? "environment: on (" + rgb(plan.environment) + "): seen behind the volume" +
                          (plan.multipleScattering ? ", and scattered by the random walks"
                                                   : "; light scattered from it needs --bounces 1 or more")
                    : "environment: off (none): the film background is seen behind the volume");
    if (facts.unusedLights) x.push_back("lights: " + std::to_string(facts.unusedLights) + " with zero colour or intensity ignored");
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
    return x;
}

std::string explainIsosurfaces(const RenderPlan& plan, const Volume* vol)
{
    const IntegratorDesc& integ = plan.integrator;
    if (plan.kernel != RayKernel::Isosurface)
        return std::string("isosurfaces: ") + (plan.isosurfaces.empty() ? "no isovalue inside the data's values" : "the grid is empty") +
               ": the background";
    const DvrShading& sh = plan.shading;
    const bool march = integ.type != IntegratorType::Exact;
    std::string vals;
    for (const IsoSurface& s : plan.isosurfaces) {
        char b[96];
        std::snprintf(b, sizeof b, "%s%g (opacity %g)", vals.empty() ? "" : ", ", s.value + vol->valueOffset, s.opacity);  // as given
        vals += b;
    }
    char b[300];
    std::snprintf(b, sizeof b, "Blinn-Phong (ambient %g, diffuse %g, specular %g, shininess %g) with %s", sh.ambient, sh.diffuse,
                  sh.specular, sh.shininess,
                  plan.lights.empty() ? "a headlight" : (std::to_string(plan.lights.size()) + " scene light(s)").c_str());
    return "isosurfaces: " + vals + ": each ray's crossings of the " +
           (march ? "trilinear field by a stepped search (samples every " + std::to_string(integ.step) +
                        " voxels, jittered, the secant between two samples on opposite sides)"
            : integ.filter == Filter::Trilinear ? std::string("trilinear field, the cubic's exact roots per cell")
                                                : std::string("nearest field, at the voxel faces")) +
           ", passing over every node whose value range holds no isovalue; normals from the " +
           (integ.filter == Filter::Nearest ? "crossed faces"
            : sh.smoothNormals               ? "voxels' central differences, interpolated (smooth)"
                                             : "interpolant's exact gradient") +
           "; shaded " + b + (plan.lights.empty() ? std::string() : "; exact shadow rays through the surfaces to every light");
}

std::string explainProjection(const RenderPlan& plan)
{
    const Blend blend = plan.integrator.blend;
    const char* what = blend == Blend::Maximum   ? "maximum intensity projection, the largest value along each ray"
                       : blend == Blend::Minimum ? "minimum intensity projection, the smallest value of the data each ray crosses"
                                                 : "average intensity, the mean value over the data each ray crosses";
    return std::string("blend: ") + what +
           (plan.kernel == RayKernel::Projection
                ? std::string(": exact (in trilinear cells the cubic's extremes, or its integral)") +
                      (blend == Blend::Average ? "" : ", passing over every node whose range cannot change it") + "; " +
                      (plan.projection.transfer ? "colour and opacity from the transfer function at that value"
                                                : "opaque grey, the value over the grid's largest")
                : std::string(" of an empty grid: the background"));
}

} // namespace brume
