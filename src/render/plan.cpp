// makePlan: the loaded scene's decisions, made once per plan: which lights deliver light, which layers the
// rays walk and with which provider, and the kernel that integrates them; what a frame can only draw blank
// is said. Each kind of frame (isosurfaces, a projection, the composite) plans only its own parts; the
// explanation is written from the finished plan (explain.cpp).
#include "plan_parts.h"
#include "describe.h"
#include "brume/core/error.h"
#include "brume/render/layered.h"
#include "brume/render/motion.h"
#include "brume/render/surfaces.h"

#include <cstdio>
#include <functional>

namespace brume {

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
// Returns the number of colour grids.
int addPreClassified(RenderPlan& plan, const Volume& vol, const TransferFunction& tf, const std::string& tag)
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
    return emits ? (grey ? 1 : 3) : 0;
}


// The lights that deliver something; the environment; the count of those that do not.
void planLights(const LoadedScene& scene, RenderPlan& plan, PlanFacts& facts)
{
    for (const LightDesc& l : scene.lights) {
        glm::dvec3 radiance = l.color * l.intensity;
        if (!positive(radiance)) { ++facts.unusedLights; continue; }
        if (l.type == LightDesc::Type::Environment) { plan.environment += radiance; continue; }
        Light out;
        out.type = l.type == LightDesc::Type::Point ? Light::Type::Point : Light::Type::Directional;
        out.direction = glm::normalize(l.direction);
        out.position = l.position;
        out.radiance = radiance;
        plan.lights.push_back(out);
    }
}

bool hasDensity(const SceneVolume& sv) { return sv.density && sv.density->tree.hasDensity() && sv.medium.densityScale > 0.0; }

// Motion blur and meshes work on each camera ray of the composite: what they do not go with (empty: nothing).
std::string perRayConflict(const LoadedScene& scene, bool multiple)
{
    const IntegratorDesc& integ = scene.integrator;
    if (multiple) return "random walks (--bounces)";
    if (integ.type == IntegratorType::PreIntegrated || integ.type == IntegratorType::Slices) return "--integrator preintegrated or slices";
    if (integ.blend != Blend::Composite) return "--blend";
    for (const SceneVolume& sv : scene.volumes)
        if (!sv.medium.isosurfaces.empty()) return "--iso";
    return "";
}

void checkPerRay(const LoadedScene& scene, bool multiple)
{
    if (scene.motionBlur) {
        std::string why = perRayConflict(scene, multiple);
        if (why.empty() && scene.integrator.backToFront) why = "--order back-to-front";
        if (!why.empty()) throw UsageError("motion blur does not go with " + why + " yet");
    }
    if (scene.surfaces && scene.surfaces->triangles() > 0) {
        const std::string why = perRayConflict(scene, multiple);
        if (!why.empty()) throw UsageError("meshes do not go with " + why + " yet");
    }
}

// One volume's isosurfaces (without a transfer function), exact crossings or the stepped search.
void planIsosurfaces(const LoadedScene& scene, const SceneVolume& sv, bool multiple, RenderPlan& plan)
{
    const IntegratorDesc& integ = scene.integrator;
    const size_t nVolumes = scene.volumes.size();
    checkPerRay(scene, multiple);
    const bool march = integ.type != IntegratorType::Exact;
    if (nVolumes > 1) throw UsageError("--iso shows one volume's surfaces (the scene has " + std::to_string(nVolumes) + " volumes)");
    if (integ.blend != Blend::Composite) throw UsageError("--iso takes no --blend");
    if (march && integ.type != IntegratorType::March)
        throw UsageError("--iso takes --integrator exact, or march for the stepped search: not preintegrated or slices");
    if (march && integ.filter == Filter::Nearest) throw UsageError("--iso with --integrator march (the stepped search) needs --filter trilinear");
    if (scene.slicePlane)
        throw UsageError("--slice-plane is drawn inside a volume's composite: it does not go with --iso on its own (give --tf too)");
    plan.isosurfaces = isovaluesInside(sv.medium.isosurfaces, sv.density, "", plan.warnings);
    if (plan.isosurfaces.empty() && sv.density) {
        plan.blank = "--iso: every isovalue lies outside the data's values (" + rangeText(*sv.density) + "): nothing is drawn";
        plan.warnings.clear();
    }
    setShading(plan.shading, sv.medium.shading, plan.lights);
    plan.shading.on = true;
    if (sv.density && sv.density->tree.hasDensity() && !plan.isosurfaces.empty()) {
        plan.kernel = RayKernel::Isosurface;
        plan.layers.push_back({sv.density, densityMedium(MediumCoeffs{}), "grid '" + sv.density->gridName + "'"});
    }
    plan.explain = {explainIsosurfaces(plan, sv.density)};
}

// Maximum, minimum or average along each ray of the one volume.
void planProjection(const LoadedScene& scene, bool multiple, RenderPlan& plan)
{
    const IntegratorDesc& integ = scene.integrator;
    const size_t nVolumes = scene.volumes.size();
    for (const SceneVolume& sv : scene.volumes) {
        if (!sv.medium.isosurfaces.empty()) throw UsageError("--iso takes no --blend");
        if (sv.medium.transfer && sv.medium.preClassify)
            throw UsageError("--classify pre does not apply to --blend projections (they classify the value they project)");
        if (sv.medium.gradientOpacity) throw UsageError("--tf-gradient does not apply to --blend projections (they show one value per ray)");
    }
    checkPerRay(scene, multiple);
    if (scene.slicePlane)
        throw UsageError("--slice-plane is drawn by the exact integrator's composite (no --integrator march, preintegrated, slices or --blend)");
    if (nVolumes > 1) throw UsageError("--blend projects one volume (the scene has " + std::to_string(nVolumes) + ")");
    if (integ.type != IntegratorType::Exact)
        throw UsageError("--blend max, min and average are exact: they take no --integrator march, preintegrated or slices");
    const SceneVolume& sv = scene.volumes.at(0);
    if (sv.density && sv.density->tree.hasDensity()) {
        plan.kernel = RayKernel::Projection;
        plan.layers.push_back({sv.density, densityMedium(MediumCoeffs{}), "grid '" + sv.density->gridName + "'"});
        plan.projection.blend = integ.blend;
        if (sv.medium.transfer) plan.projection.transfer = placedTransfer(*sv.medium.transfer, *sv.density);
        plan.projection.scale = 1.0 / std::max(1e-300, double(sv.density->tree.valueRange().hi));
    }
    if (hasDensity(sv) && sv.medium.transfer && !scene.surfaces)
        plan.blank = transparentOver(placedTransfer(*sv.medium.transfer, *sv.density), *sv.density, "");
    plan.explain = {explainProjection(plan)};
}

// One volume's layers in the composite: its density (or its transfer function's, classified before or
// after interpolation) and the further grids it emits from.
void addVolume(const LoadedScene& scene, size_t i, RenderPlan& plan, PlanFacts& facts)
{
    const IntegratorDesc& integ = scene.integrator;
    const SceneVolume& sv = scene.volumes[i];
    const MediumDesc& md = sv.medium;
    const size_t nVolumes = scene.volumes.size();
    VolumeFacts& f = facts.volumes.emplace_back();
    f.tag = nVolumes > 1 ? "volume[" + std::to_string(i) + "] " : "";
    const std::string& tag = f.tag;
    const size_t firstLayer = plan.layers.size();
    f.density = hasDensity(sv);
    for (const GridMediumKind& k : gridMediumKinds()) f.fromGrids = f.fromGrids || !(md.*k.grid).empty();
    const bool layerScatters = f.density && positive(md.sigmaS);
    MediumCoeffs c;
    c.sigmaS = md.sigmaS * md.densityScale;
    c.sigmaT = md.sigmaA * md.densityScale + c.sigmaS;
    c.emission = f.fromGrids ? glm::dvec3(0.0) : md.emission * md.densityScale;
    c.g = md.g;
    f.emission = c.emission;
    const bool lit = layerScatters && (!plan.lights.empty() || (integ.bounces > 0 && positive(plan.environment)));
    const ColorGrid* color = nullptr;
    if (!md.colorGrid.empty() && lit) {
        if (!sv.color) throw UsageError(tag + "colour grid '" + md.colorGrid + "' was not loaded");
        color = sv.color;
    }
    f.colored = color;
    if (f.density && md.transfer) {
        f.placed = placedTransfer(*md.transfer, *sv.density);
        const TransferFunction& placed = *f.placed;
        const std::string clear = transparentOver(placed, *sv.density, tag);
        if (!clear.empty() && md.isosurfaces.empty() && nVolumes == 1 && !scene.surfaces && !scene.slicePlane) plan.blank = clear;
        if (md.preClassify) {
            if (md.shading.on || md.gradientOpacity || !md.isosurfaces.empty())
                throw UsageError(tag + "--shade, --tf-gradient and --iso apply to post-classification (the value itself): drop --classify pre");
            f.preClassifiedColours = addPreClassified(plan, *sv.density, placed, tag);
        } else {
            plan.layers.push_back({sv.density, transferMedium(placed), tag + "grid '" + sv.density->gridName + "'", md.shading.on});
            if (!md.isosurfaces.empty()) {
                if (integ.type != IntegratorType::Exact || integ.filter != Filter::Trilinear)
                    throw UsageError(tag + "--iso inside --tf is composited by the exact integrator with the trilinear filter");
                f.isosurfaces = std::make_shared<std::vector<IsoSurface>>(isovaluesInside(md.isosurfaces, sv.density, tag, plan.warnings));
                plan.layers.back().isosurfaces = f.isosurfaces;
                setShading(plan.shading, md.shading, plan.lights);
            }
            if (md.gradientOpacity) {
                if (integ.type != IntegratorType::March && integ.type != IntegratorType::Slices)
                    throw UsageError(tag + "--tf-gradient makes extinction depend on the gradient, which no closed form or table "
                                           "follows: use --integrator march or slices");
                plan.layers.back().gradientOpacity = std::make_shared<GradientOpacity>(*md.gradientOpacity);
                f.gradientOpacity = true;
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
            f.shaded = true;
            f.gradientScale = sh.gradientScale;
        }
    } else if (f.density) {
        plan.layers.push_back({sv.density, densityMedium(c, color), tag + "density '" + sv.density->gridName + "'"});
    }
    for (const GridMediumKind& k : gridMediumKinds()) {
        const std::string& name = md.*k.grid;
        if (name.empty()) continue;
        const auto grid = sv.grids.find(k.name);
        if (grid == sv.grids.end() || !grid->second) throw UsageError(tag + k.name + " grid '" + name + "' was not loaded");
        plan.layers.push_back({grid->second, k.make(md), tag + k.name + " grid '" + name + "'"});
    }
    plan.colored = plan.colored || color;
    if (!md.velocityGrid.empty() && scene.motionBlur) {
        if (!sv.velocity) throw UsageError(tag + "velocity grid '" + md.velocityGrid + "' was not loaded");
        for (size_t k = firstLayer; k < plan.layers.size(); ++k) plan.layers[k].velocity = sv.velocity;
        facts.moving = facts.moving || plan.layers.size() > firstLayer;
    }
}

// Emission and absorption (and scattering) through every volume's layers: the kernel follows from the
// integrator and what the layers are.
void planComposite(const LoadedScene& scene, bool multiple, RenderPlan& plan, PlanFacts& facts)
{
    const IntegratorDesc& integ = scene.integrator;
    for (size_t i = 0; i < scene.volumes.size(); ++i) addVolume(scene, i, plan, facts);
    for (const Layer& l : plan.layers) plan.emission = plan.emission || l.medium->emits();
    plan.scattering = facts.scatters && !plan.lights.empty();
    plan.multipleScattering = multiple;
    plan.shadowCache = integ.shadowCache && plan.scattering;
    checkPerRay(scene, multiple);
    if (scene.motionBlur) plan.motionBlur = *scene.motionBlur;
    if (scene.surfaces && scene.surfaces->triangles() > 0) plan.surfaces = scene.surfaces;
    if (scene.slicePlane) {
        if (integ.type != IntegratorType::Exact)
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
        }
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
    MediumCoeffs unusedCoeffs;
    // Back to front is the layered integrators' (they keep each piece); so is the slice plane (a piece).
    const bool oneProportional = plan.layers.size() == 1 && plan.layers[0].medium->proportional(unusedCoeffs) && !integ.backToFront &&
                                 !scene.slicePlane;
    const bool march = integ.type != IntegratorType::Exact;
    if (plan.layers.empty()) plan.kernel = RayKernel::Background;
    else if (integ.type == IntegratorType::PreIntegrated) plan.kernel = RayKernel::PreIntegrated;
    else if (integ.type == IntegratorType::Slices) plan.kernel = RayKernel::Slices;
    else if (march) plan.kernel = oneProportional && !plan.scattering && !plan.multipleScattering ? RayKernel::March : RayKernel::LayeredMarch;
    else plan.kernel = oneProportional ? RayKernel::ClosedForm : RayKernel::Layered;
    if (facts.moving) {
        plan.kernel = RayKernel::MotionMarch;
        for (const Layer& l : plan.layers) plan.velocities.push_back(l.velocity);
    }
    plan.explain = explainComposite(scene, plan, facts);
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

std::vector<PlanPartUse> planParts(const RenderPlan& plan)
{
    std::vector<PlanPartUse> out;
    auto use = [&](bool used, PlanPart part, const char* name) {
        if (used) out.push_back({part, name});
    };
    bool pointLights = false, shaded = false, gradient = false, surfacesInTransfer = false;
    for (const Light& l : plan.lights) pointLights = pointLights || l.type != Light::Type::Directional;
    for (const Layer& l : plan.layers) {
        shaded = shaded || l.shaded;
        gradient = gradient || l.gradientOpacity;
        surfacesInTransfer = surfacesInTransfer || (l.isosurfaces && !l.isosurfaces->empty());
    }
    use(plan.kernel == RayKernel::Isosurface || surfacesInTransfer, PlanPart::Isosurfaces, "isosurfaces (--iso)");
    use(plan.kernel == RayKernel::PreIntegrated, PlanPart::PreIntegration, "pre-integration (--integrator preintegrated)");
    use(plan.kernel == RayKernel::Slices, PlanPart::ObjectOrder, "object order (--integrator slices)");
    use(plan.kernel == RayKernel::MotionMarch, PlanPart::VelocityMotion, "motion blur from velocity grids");
    use(bool(plan.motionBlur), PlanPart::MotionBlur, "motion blur");
    use(bool(plan.surfaces), PlanPart::Meshes, "meshes");
    use(plan.multipleScattering, PlanPart::MultipleScattering, "multiple scattering (--bounces)");
    use(plan.scattering && pointLights, PlanPart::PointLights, "point lights");
    use(bool(plan.slice), PlanPart::SlicePlane, "a slice plane (--slice-plane)");
    use(plan.layers.size() > 1, PlanPart::SeveralGrids, "several grids in one frame (emission or temperature grids, several volumes)");
    use(shaded, PlanPart::Shading, "DVR shading (--shade)");
    use(gradient, PlanPart::GradientOpacity, "gradient opacity (--tf-gradient)");
    use(plan.colored, PlanPart::ColourGrid, "a colour grid");
    return out;
}

RenderPlan makePlan(const LoadedScene& scene)
{
    RenderPlan plan;
    plan.shadowCaches = std::make_shared<ShadowCacheStore>();
    const IntegratorDesc& integ = scene.integrator;
    plan.integrator = integ;
    PlanFacts facts;
    planLights(scene, plan, facts);
    const SceneVolume* iso = nullptr;  // the volume whose isosurfaces (without a transfer function) the frame shows
    for (size_t i = 0; i < scene.volumes.size(); ++i) {
        const SceneVolume& sv = scene.volumes[i];
        const MediumDesc& md = sv.medium;
        const std::string tag = scene.volumes.size() > 1 ? "volume[" + std::to_string(i) + "] " : "";
        if (md.shading.on && !md.transfer && md.isosurfaces.empty())
            throw UsageError(tag + "--shade shades a transfer function's volume (--tf) or isosurfaces (--iso): without either it changes nothing");
        if (md.shading.on && integ.blend != Blend::Composite)
            throw UsageError(tag + "--shade does not apply to --blend projections (a projection shows one value per ray, unlit)");
        facts.scatters = facts.scatters || (hasDensity(sv) && positive(md.sigmaS));
        if (!iso && !md.isosurfaces.empty() && !md.transfer) iso = &sv;
    }
    const bool multiple = facts.scatters && integ.bounces > 0 && (!plan.lights.empty() || positive(plan.environment));
    if (iso) planIsosurfaces(scene, *iso, multiple, plan);
    else if (integ.blend != Blend::Composite) planProjection(scene, multiple, plan);
    else planComposite(scene, multiple, plan, facts);
    return plan;
}

} // namespace brume
