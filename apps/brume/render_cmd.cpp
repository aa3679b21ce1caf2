#include "brume/brume.h"
#include "brume/core/error.h"
#include "brume/core/parse.h"
#include "brume/gpu/gpu.h"
#include "brume/scene/frames.h"
#include "cli.h"
#include "commands.h"
#include "render_json.h"
#include "render_options.h"
#include "sequence_file.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <thread>
#include <unistd.h>

namespace brume {

namespace {

const char* kRenderAbout =
    "Renders FILE with a camera that frames it, or the scene described by SCENE.json; options given here\n"
    "override the scene file. FILE is a .vdb file (its first float grid, or --grid NAME; other scalar\n"
    "grids and point grids are read as density) or anything brume convert reads (NanoVDB, NIfTI, NRRD,\n"
    "MRC/CCP4, raw arrays, meshes), converted in memory with the placement convert gives it. .exr is\n"
    "linear RGBA float (premultiplied alpha), .png is 8-bit sRGB with straight alpha. Options take their\n"
    "value as the next argument or after '=' (--res=640x360).\n";

// The camera turned by `turn` (a share of a full turn) about its up axis through its look-at point.
Camera turned(const Camera& cam, double turn)
{
    Camera c = cam;
    const glm::dvec3 axis = glm::normalize(cam.up), v = cam.eye - cam.lookAt;
    const double a = 2.0 * M_PI * turn, ca = std::cos(a), sa = std::sin(a);
    // Rodrigues' rotation of the eye's offset.
    const glm::dvec3 r = v * ca + glm::cross(axis, v) * sa + axis * glm::dot(axis, v) * (1.0 - ca);
    c.eye = cam.lookAt + r;
    c.prepare();
    return c;
}

std::string human(double v)
{
    char buf[32];
    if (v >= 1e9) std::snprintf(buf, sizeof buf, "%.2fG", v / 1e9);
    else if (v >= 1e6) std::snprintf(buf, sizeof buf, "%.2fM", v / 1e6);
    else if (v >= 1e3) std::snprintf(buf, sizeof buf, "%.1fk", v / 1e3);
    else std::snprintf(buf, sizeof buf, "%.0f", v);
    return buf;
}

// One frame of a sequence: its number, the box the camera frames (the whole sequence's) and the medium
// chosen once for the sequence.
struct FramePass {
    std::optional<int> frame;
    std::optional<Box> framing;
    std::optional<ChosenCoefficients> chosen;
};

// Loads the scene, plans it, says what was chosen, renders and writes the frame (or a turntable of them).
int renderWith(const RenderArgs& ra, const FramePass& pass)
{
    const std::optional<GpuOptions> gpu = gpuOptions(ra);
    const SceneDesc desc = sceneFromArgs(ra, pass.frame);
    std::string output = desc.film.output;
    if (output.empty()) throw UsageError("render: missing -o OUT.exr|OUT.png");
    std::string outExt = output.substr(std::min(output.size(), output.rfind('.') + 1));
    for (char& c : outExt) c = char(std::tolower(static_cast<unsigned char>(c)));
    if (ra.tileCount > 0 && outExt != "exr")
        throw UsageError("--tile writes a part of the frame as an EXR data window: the output must be .exr");
    if (gpu && !desc.film.aovs.empty()) throw UsageError("--aov: the layers are written by the CPU path (no --device gpu)");
    if (!desc.film.aovs.empty() && outExt != "exr")
        throw UsageError("--aov: the layers are written as channels of an EXR; " + output + " is not one (write OUT.exr)");
    if (pass.frame) output = frameFile(output, *pass.frame);
    checkWritable(output);

    LoadOptions lo = loadOptions(ra, pass.frame);
    lo.framing = pass.framing;
    lo.chosen = pass.chosen;
    Scene scene = loadScene(desc, lo);
    scene.desc.film.output = output;
    const Camera& cam = scene.camera;
    if (!ra.quiet) {
        for (const std::string& n : scene.notes) std::fprintf(stderr, "brume: %s\n", n.c_str());
        for (const std::string& w : scene.warnings) std::fprintf(stderr, "brume: warning: %s\n", w.c_str());
    }
    FrameRequest request;
    request.options.threads = ra.threads;
    request.options.progress = !ra.quiet;
    if (ra.tileCount > 0) {
        if (ra.tileCount > cam.height)
            throw UsageError("--tile: " + std::to_string(ra.tileCount) + " parts of a frame " + std::to_string(cam.height) + " rows high");
        std::tie(request.options.rowBegin, request.options.rowEnd) = tileRows(ra.tileIndex, ra.tileCount, cam.height);
    }
    if (!ra.error.empty() && !ra.dryRun) {
        const std::string line = chooseSetting(scene, parseNumber(ra.error, "--error"), request);
        if (!ra.quiet) std::fprintf(stderr, "brume: --error %s: %s\n", ra.error.c_str(), line.c_str());
    }
    const RenderPlan& plan = scene.plan;
    // What the GPU does with the plan, or its refusal, before any note.
    const std::vector<std::string> gpuLines = gpu ? gpuExplain(plan, *gpu) : std::vector<std::string>{};
    if (!ra.quiet && !ra.explain)
        for (const std::string& line : scene.chosen) std::fprintf(stderr, "brume: note: %s\n", line.c_str());
    const FrameFacts facts = frameFacts(scene);
    if (ra.explain && ra.json) std::printf("%s\n", planJson(facts).c_str());
    else if (ra.explain) printExplain(facts);
    if (gpu && ra.explain && !ra.json)
        for (const std::string& line : gpuLines) std::printf("plan: %s\n", line.c_str());
    if (ra.dryRun) return 0;
    RenderStats stats;
    std::unique_ptr<GpuRenderer> gpuRenderer;
    if (gpu) {
        gpuRenderer = std::make_unique<GpuRenderer>(plan, *gpu);
        const GpuRenderer::Facts& f = gpuRenderer->facts();
        if (!ra.quiet) {
            std::fprintf(stderr, "brume: gpu: %s; upload %.3f s (atlas %dx%dx%d bricks, %.1f MiB; tree %.1f MiB), compile %.3f s\n",
                         f.device.c_str(), f.uploadSeconds, f.bricks[0], f.bricks[1], f.bricks[2], f.atlasBytes / 1048576.0,
                         f.treeBytes / 1048576.0, f.compileSeconds);
            if (f.latticeRays > 0)
                std::fprintf(stderr, "brume: gpu: light lattices at every %d%s voxel: %s walks in %.3f s\n", f.latticeStride,
                             f.latticeStride == 1 ? "" : "th", human(f.latticeRays).c_str(), f.latticeSeconds);
        }
    }
    const FilmDesc& film = scene.desc.film;
    auto frame = [&](const std::optional<Camera>& c, RenderStats& st) {
        FrameRequest r = request;
        r.camera = c;
        Image img = gpuRenderer ? gpuRenderer->render(c.value_or(cam), film, st) : renderFrame(scene, r, st);
        stampFrame(img, c.value_or(cam), ra.commandLine, plan, st);
        if (ra.tileCount > 0) img.attributes.emplace_back("brume/tile", std::to_string(ra.tileIndex) + "/" + std::to_string(ra.tileCount));
        return img;
    };
    if (ra.turntable > 0) {
        double device = 0.0;  // the GPU's own time, dispatch to finished, without the readback
        for (int k = 0; k < ra.turntable; ++k) {
            RenderStats st;
            const std::string out = frameFile(output, k);
            writeImage(out, frame(turned(cam, double(k) / ra.turntable), st));
            stats.rays += st.rays;
            stats.seconds += st.seconds;
            stats.cacheRays += st.cacheRays;
            stats.cacheSeconds += st.cacheSeconds;
            if (gpuRenderer) device += gpuRenderer->facts().lastFrameSeconds;
            if (!ra.quiet && isatty(2))
                std::fprintf(stderr, "brume: turntable frame %d/%d in %.3f s -> %s\n", k + 1, ra.turntable, st.seconds, out.c_str());
        }
        if (!ra.quiet) {
            std::fprintf(stderr, "brume: turntable of %d frames %dx%d in %.3f s (%.2f ms a frame, %.1f frames/s) -> %s\n", ra.turntable,
                         cam.width, cam.height, stats.seconds, 1e3 * stats.seconds / ra.turntable, ra.turntable / std::max(stats.seconds, 1e-9),
                         frameFile(output, 0).c_str());
            if (stats.cacheSeconds > 0.0)
                std::fprintf(stderr, "brume: transmittance caches: %s rays in %.3f s of that, built for the first frame and reused by the others\n",
                             human(stats.cacheRays).c_str(), stats.cacheSeconds);
            if (gpuRenderer)
                std::fprintf(stderr, "brume: on the device: %.2f ms a frame (%.1f frames/s) without the readback\n", 1e3 * device / ra.turntable,
                             ra.turntable / std::max(device, 1e-9));
        }
        return 0;
    }
    Image img = frame(std::nullopt, stats);
    writeImage(output, img);
    const int nThreads = ra.threads > 0 ? ra.threads : int(std::max(1u, std::thread::hardware_concurrency()));
    if (!ra.statsJson.empty()) writeStatsJson(ra.statsJson, facts, stats, img.width, img.height, nThreads, output);
    if (ra.quiet) return 0;
    if (gpuRenderer) {
        const GpuRenderer::Facts& f = gpuRenderer->facts();
        std::fprintf(stderr, "brume: %dx%d in %.3f s on the gpu (frame %.2f ms, readback %.2f ms) -> %s\n", img.width, img.height,
                     stats.seconds, 1e3 * f.lastFrameSeconds, 1e3 * f.lastReadbackSeconds, output.c_str());
        return 0;
    }
    std::string samples = scene.desc.integrator.type == IntegratorType::March ? ", " + human(double(stats.samples)) + " samples" : std::string();
    samples += ", " + human(double(stats.shadowRays)) + " shadow rays, " + human(double(stats.inscatter)) + " scatter events, " +
               human(double(stats.emissionLookups)) + " emission lookups, " + human(double(stats.colorLookups)) + " colour lookups";
    if (stats.inscatterLimited) samples += ", " + human(double(stats.inscatterLimited)) + " in-scattering pieces at the refinement limit";
    if (stats.cacheRays)
        samples += " (+" + human(double(stats.cacheRays)) + " building the transmittance cache in " +
                   std::to_string(stats.cacheSeconds).substr(0, 5) + " s)";
    std::fprintf(stderr, "brume: %dx%d in %.3f s (%d threads): %s rays, %s cells (%s cells/s)%s -> %s\n", img.width, img.height,
                 stats.seconds, nThreads, human(double(stats.rays)).c_str(), human(double(stats.cells)).c_str(),
                 human(double(stats.cells) / std::max(stats.seconds, 1e-9)).c_str(), samples.c_str(), output.c_str());
    return 0;
}

// --frames A-B: each frame rendered as its own render (its files' patterns filled in), after a first pass
// that loads every frame for the box of its density, so that an automatic camera frames the whole sequence
// and does not jump; --resume skips the frames whose output exists.
int renderSequence(const RenderArgs& ra)
{
    const auto [a, b] = parseFrames(ra.frames, "--frames");
    if (ra.turntable > 0) throw UsageError("--frames and --turntable both make a sequence of frames; give one");
    if (!ra.error.empty()) throw UsageError("--error chooses for one frame: it does not go with --frames");
    if (ra.onlyFrame && (*ra.onlyFrame < a || *ra.onlyFrame > b))
        throw UsageError("--frame " + std::to_string(*ra.onlyFrame) + " is not in --frames " + ra.frames);
    const bool framed = !(ra.given("--eye") && ra.given("--look-at"));
    // The first pass: every frame's box, and the medium chosen from the frame with the largest box where
    // no coefficient is given (or both from --sequence-file).
    std::optional<Box> box;
    std::optional<ChosenCoefficients> chosen;
    double largest = -1.0;
    int chosenFrame = -1;
    const bool stored = !ra.sequenceFile.empty() && std::filesystem::exists(ra.sequenceFile);
    if (stored) readSequenceFile(ra.sequenceFile, a, b, box, chosen, chosenFrame);
    // Where no file name has a frame number, every frame holds the same volumes: one frame says it all
    // (a keyframed camera around a still volume loads it once here, not once a frame).
    bool moving = hasFramePattern(ra.input);
    if (ra.fromScene())
        for (const VolumeDesc& v : parseSceneFile(ra.input).volumes) moving = moving || hasFramePattern(v.file);
    for (int f = a; f <= (moving ? b : a) && !stored; ++f) {
        LoadOptions first = loadOptions(ra, f);
        first.firstPass = true;
        const Scene s = loadScene(sceneFromArgs(ra, f), first);
        const std::optional<Box>& one = s.densityBox;
        const std::optional<ChosenCoefficients>& c = s.chosenCoefficients;
        if (!one) continue;
        box = box ? std::make_pair(glm::min(box->first, one->first), glm::max(box->second, one->second)) : *one;
        const glm::dvec3 size = one->second - one->first;
        if (c && size.x * size.y * size.z > largest) {
            largest = size.x * size.y * size.z;
            chosen = c;
            chosenFrame = f;
        }
    }
    if (!ra.sequenceFile.empty() && !stored) writeSequenceFile(ra.sequenceFile, a, b, box, chosen, chosenFrame);
    if (chosen && !ra.quiet)
        std::fprintf(stderr, "brume: note: --frames: the medium is chosen once, from frame %d (the largest box), for every frame\n",
                     chosenFrame);
    int rendered = 0, skipped = 0;
    for (int f = ra.onlyFrame.value_or(a); f <= (ra.onlyFrame ? *ra.onlyFrame : b); ++f) {
        FramePass fr{f, box && framed ? box : std::nullopt, chosen};
        if (ra.resume) {
            // The output this frame writes, found the way renderWith finds it.
            std::string out;
            for (const auto& [o, v] : ra.values)
                if (o == findKnob("-o")) out = v.back();
            if (out.empty() && ra.fromScene()) out = parseSceneFile(ra.input).film.output;
            const std::string file = frameFile(out, f);
            if (!out.empty() && std::filesystem::exists(file)) {
                ++skipped;
                if (!ra.quiet) std::fprintf(stderr, "brume: frame %d: %s exists, skipped (--resume)\n", f, file.c_str());
                continue;
            }
        }
        if (!ra.quiet) std::fprintf(stderr, "brume: frame %d (%d of %d)\n", f, f - a + 1, b - a + 1);
        renderWith(ra, fr);
        ++rendered;
    }
    if (!ra.quiet)
        std::fprintf(stderr, "brume: frames %d-%d: %d rendered, %d skipped (--resume)\n", a, b, rendered, skipped);
    return 0;
}

} // namespace

int renderCommand(const std::vector<std::string>& args)
{
    RenderArgs ra;
    CLI::App app(kRenderAbout, "brume render");
    setUpCommand(app);
    declareRenderOptions(app, ra);
    if (!parseCommand(app, "render", args)) return 0;
    ra.commandLine = "brume render";
    for (const std::string& a : args) ra.commandLine += " " + a;
    if (ra.dryRun) ra.explain = true;
    setLibraryWarnings(!ra.quiet);
    if (ra.json && !ra.explain) throw UsageError("--json goes with --explain or --dry-run");
    if (!ra.error.empty()) {
        if (!(parseNumber(ra.error, "--error") > 0)) throw UsageError("--error: expected a positive RMSE, got '" + ra.error + "'");
        if (!ra.quality.empty()) throw UsageError("--error and --quality choose the same settings; give one");
    }
    if (!ra.error.empty() && ra.device != "cpu") throw UsageError("--error chooses among the CPU's methods: it does not go with --device gpu");
    if (!ra.tile.empty()) {
        const size_t slash = ra.tile.find('/');
        if (slash == std::string::npos) throw UsageError("--tile: expected I/N, got '" + ra.tile + "'");
        ra.tileCount = int(parseInteger(ra.tile.substr(slash + 1), "--tile", 1, 1 << 20));
        ra.tileIndex = int(parseInteger(ra.tile.substr(0, slash), "--tile", 0, ra.tileCount - 1));
        if (ra.turntable > 0) throw UsageError("--tile renders part of one frame: not with --turntable");
        if (!ra.error.empty()) throw UsageError("--tile: --error chooses from timings, which differ between tasks: give the setting instead");
        if (ra.device != "cpu") throw UsageError("--tile renders on the CPU");
    }
    if (!ra.frames.empty()) return renderSequence(ra);
    if (ra.resume) throw UsageError("--resume goes with --frames");
    if (ra.onlyFrame || !ra.sequenceFile.empty()) throw UsageError("--frame and --sequence-file go with --frames");
    return renderWith(ra, {});
}

} // namespace brume
