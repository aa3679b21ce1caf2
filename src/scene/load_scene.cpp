// loadScene: a scene description to a planned frame. The order matters and is the user's view of it: read
// the volumes, frame the camera over them and the meshes, choose what nobody gave (the default look, the
// coefficients), read the further grids the media name, then plan.
#include "brume/brume.h"
#include "brume/convert/convert.h"
#include "brume/core/error.h"
#include "brume/scene/frames.h"

#include <cstdio>

namespace brume {

namespace {

// Every grid read is screened for voxels that are not a density: refused with `strict`, otherwise counted
// for one warning.
struct Screen {
    bool strict = false;
    SanitizeReport bad;
    std::string grids;

    Volume operator()(Volume v)
    {
        const SanitizeReport& s = v.sanitized;
        if (strict && s.total())
            throw IoError(v.file + ": grid '" + v.gridName + "' has " + std::to_string(s.total()) +
                          " voxels that are not a density (" + std::to_string(s.nan) + " NaN, " + std::to_string(s.infinite) +
                          " infinite, " + std::to_string(s.negative) + " negative; --strict)");
        if (s.total()) {
            bad.nan += s.nan;
            bad.infinite += s.infinite;
            bad.negative += s.negative;
            grids += (grids.empty() ? "" : ", ") + v.file + " '" + v.gridName + "'";
        }
        return v;
    }
};

Box unite(const std::optional<Box>& a, const Box& b)
{
    return a ? Box(glm::min(a->first, b.first), glm::max(a->second, b.second)) : b;
}

std::string chosenLine(const ChosenCoefficients& c, size_t i, size_t volumes)
{
    char b[320];
    std::snprintf(b, sizeof b,
                  "medium%s: chosen from the volume (no coefficient given): sigma_a %.4g, sigma_s %.4g per unit density "
                  "per world unit, an optical depth of %g across its %.4g-unit box at its mean density %.4g",
                  volumes > 1 ? ("[" + std::to_string(i) + "]").c_str() : "", c.sigmaA, c.sigmaS, kChosenDepth, c.extent,
                  c.meanDensity);
    return b;
}

} // namespace

Scene loadScene(const SceneDesc& desc, const LoadOptions& opt)
{
    Scene out;
    out.storage = std::make_shared<SceneStorage>();
    SceneStorage& store = *out.storage;
    SceneDesc& scene = out.desc;
    scene = desc;
    // A keyframed camera at this frame (the first key's without one).
    const CameraDesc keyed = desc.camera;
    const double frameNumber = opt.frame ? double(*opt.frame) : keyed.keys.empty() ? 0.0 : keyed.keys.front().frame;
    scene.camera = keyed.atFrame(frameNumber);
    if (opt.frame)
        for (VolumeDesc& v : scene.volumes)
            if (hasFramePattern(v.file)) v.file = frameFile(v.file, *opt.frame);
    const bool trilinear = scene.integrator.filter == Filter::Trilinear;

    Screen screen;
    screen.strict = opt.strict;
    auto load = [&](size_t i, const std::string& grid) {
        // Values read as values (not densities) keep a scan's part below 0, stored shifted (volume.h).
        const MediumDesc& md = scene.volumes[i].medium;
        if (md.transfer || !md.isosurfaces.empty() || scene.integrator.blend != Blend::Composite)
            scene.volumes[i].read.keepNegative = true;
        try {
            return screen(readVolume(scene.volumes[i].file, grid, scene.volumes[i].read));
        } catch (const IoError& e) {
            if (opt.sceneFile.empty()) throw;
            throw IoError(opt.sceneFile + ": volumes[" + std::to_string(i) + "]: " + e.what());
        }
    };
    for (size_t i = 0; i < scene.volumes.size(); ++i) store.volumes.push_back(load(i, scene.volumes[i].grid));
    if (!store.volumes.empty()) {
        const Volume& vol = store.volumes.front();
        // A level set with nothing else asked of it shows its zero surface (the value levelSetZero, volume.h).
        MediumDesc& first = scene.volumes[0].medium;
        const bool zeroSurface = vol.levelSetZero > 0.0 && !first.coefficientsGiven && first.isosurfaces.empty() &&
                                 scene.integrator.blend == Blend::Composite && scene.integrator.type == IntegratorType::Exact;
        if (zeroSurface) {
            IsoSurface iso;
            iso.value = vol.levelSetZero;
            first.isosurfaces.push_back(iso);
            first.coefficientsGiven = true;
        }
        out.notes = vol.notes;
        if (!vol.tree.hasDensity())
            out.notes.push_back("note: " + vol.file + ": grid '" + vol.gridName + "' holds no density; the image is the background");
        if (vol.levelSetZero > 0.0) {
            char b[64];
            std::snprintf(b, sizeof b, "%g", vol.levelSetZero);
            out.notes.push_back("note: " + vol.file + ": grid '" + vol.gridName + "' is a level set, stored as " + b + " - distance: " +
                                (zeroSurface ? "rendering its zero surface (--iso " + std::to_string(vol.levelSetZero) + ")"
                                             : "rendered as that field (--iso at the half-width shows its zero surface)"));
        }
    }

    // The camera frames the volumes' density (or a sequence's box) and the meshes, built once here.
    std::optional<Box> framed;
    for (const Volume& v : store.volumes) {
        Box b;
        v.densityBoundsWorld(trilinear, b.first, b.second);
        framed = unite(framed, b);
        if (v.tree.hasDensity()) out.densityBox = unite(out.densityBox, b);  // a sequence's first pass reads it
    }
    if (opt.framing) framed = opt.framing;
    const LoadedSurfaces meshes = loadSurfaces(scene, opt.sceneFile, framed);
    if (meshes.meshBox) framed = unite(framed, *meshes.meshBox);
    const Box box = framed.value_or(Box(glm::dvec3(-0.5), glm::dvec3(0.5)));
    const CameraDesc& cd = scene.camera;
    Camera& cam = out.camera;
    cam = frameBox(box.first, box.second, cd.type, cd.fovDeg, cd.width, cd.height);
    if (cd.lookAt) cam.lookAt = *cd.lookAt;
    if (cd.eye) cam.eye = *cd.eye;
    // The framed view's up (+z where a thin volume is seen along x or y) unless an up or an eye is given.
    if (cd.eye || cd.up) cam.up = cd.up.value_or(glm::dvec3(0, 1, 0));
    if (cd.orthoWidth) cam.orthoWidth = *cd.orthoWidth;
    try {
        cam.prepare();
    } catch (const ValueError& e) {
        throw UsageError(e.what());
    }

    // The default look (a key light and a sky fill, the transmittance cache at every 4th voxel unless a
    // shadow setting was given), and coefficients chosen from the volume for a medium that gives none.
    const bool defaultLook = opt.defaultLook && !store.volumes.empty() && !scene.volumes[0].medium.coefficientsGiven &&
                             scene.integrator.blend == Blend::Composite && scene.lights.empty();
    if (defaultLook) {
        scene.lights.push_back(defaultKeyLight(cam));
        if (!opt.shadowsGiven) {
            scene.integrator.shadowCache = true;
            scene.integrator.shadowCacheStride = 4;
        }
        out.chosen.push_back("look: default (a file, and no medium, light or scene given): a key light from the upper left of "
                             "the view and a sky fill scattered without shadows; give --sigma-a, --light or a scene for your own");
    }
    for (size_t i = 0; i < scene.volumes.size(); ++i) {
        MediumDesc& m = scene.volumes[i].medium;
        const Volume& v = store.volumes[i];
        if (m.coefficientsGiven) continue;
        // A sequence's frames take one choice, so that the medium does not change.
        const ChosenCoefficients c = i == 0 && opt.chosen ? *opt.chosen : chooseCoefficients(v, trilinear, !scene.lights.empty());
        if (!(c.sigmaT > 0.0)) continue;
        if (i == 0 && v.tree.hasDensity()) out.chosenCoefficients = c;
        m.sigmaA = glm::dvec3(c.sigmaA);
        m.sigmaS = glm::dvec3(c.sigmaS);
        if (defaultLook) m.emission = m.sigmaS * kSkyFill;
        out.chosen.push_back(chosenLine(c, i, scene.volumes.size()));
    }
    if (opt.firstPass) return out;

    // Motion blur with a keyframed camera: the camera at each sample's time.
    if (scene.motionBlur && !keyed.keys.empty())
        out.cameraAt = [keyed, frameNumber, cam](double tf) {
            const CameraKey k = keyed.poseAt(frameNumber + tf);
            Camera c = cam;
            c.eye = k.eye;
            c.lookAt = k.lookAt;
            c.up = *k.up;
            c.fovDeg = *k.fovDeg;
            c.prepare();
            return c;
        };
    // The grids each medium names live in that volume's file; each keeps its own tree and transform.
    LoadedScene& loaded = out.loaded;
    loaded.lights = scene.lights;
    loaded.integrator = scene.integrator;
    loaded.slicePlane = scene.slicePlane;
    loaded.surfaces = meshes.surfaces;
    loaded.motionBlur = scene.motionBlur;
    for (size_t i = 0; i < scene.volumes.size(); ++i) {
        const VolumeDesc& vd = scene.volumes[i];
        const MediumDesc& md = vd.medium;
        SceneVolume sv{&store.volumes[i], md};
        bool named = !md.colorGrid.empty() || !md.velocityGrid.empty();
        for (const GridMediumKind& k : gridMediumKinds()) named = named || !(md.*k.grid).empty();
        if (named && inputFormat(vd.file, vd.read.from) != "vdb")
            throw UsageError("emission, temperature and colour grids are further grids of a .vdb file; " + vd.file + " is not one");
        for (const GridMediumKind& k : gridMediumKinds())
            if (!(md.*k.grid).empty()) sv.grids[k.name] = &store.grids.emplace_back(load(i, md.*k.grid));
        const bool lit = !scene.lights.empty() && glm::any(glm::greaterThan(md.sigmaS, glm::dvec3(0.0)));
        if (!md.colorGrid.empty() && lit) {
            ColorGrid& cg = store.colors.emplace_back();
            int k = 0;
            for (Volume& c : loadVectorComponents(vd.file, md.colorGrid)) cg.component[k++] = &store.grids.emplace_back(screen(std::move(c)));
            sv.color = &cg;
        }
        if (!md.velocityGrid.empty() && scene.motionBlur) {
            VelocityGrid& vg = store.velocities.emplace_back();
            int k = 0;
            for (Volume& c : loadVectorComponents(vd.file, md.velocityGrid, true))
                vg.part[k++] = &store.grids.emplace_back(screen(std::move(c)));
            sv.velocity = &vg;
        }
        loaded.volumes.push_back(sv);
    }
    try {
        out.plan = makePlan(loaded);
    } catch (const ValueError& e) {
        throw UsageError(e.what());
    }
    // Settings that cannot draw anything of this data: refused, naming its values; a frame of a sequence
    // may be legitimately blank (the smoke has not started), so there it is a warning.
    out.warnings = out.plan.warnings;
    if (!out.plan.blank.empty()) {
        if (!opt.frame) throw ValueError(out.plan.blank);
        out.warnings.push_back("frame " + std::to_string(*opt.frame) + ": " + out.plan.blank);
    }
    const SanitizeReport& bad = screen.bad;
    if (bad.total())
        out.warnings.push_back(std::to_string(bad.total()) + " voxels are not a density (" + std::to_string(bad.nan) + " NaN, " +
                               std::to_string(bad.infinite) + " infinite, " + std::to_string(bad.negative) + " negative) in " +
                               screen.grids + "; rendered as 0");
    return out;
}

} // namespace brume
