#include "render_options.h"
#include "brume/core/error.h"
#include "brume/core/parse.h"
#include "cli.h"

#include <sstream>

namespace brume {

// Declares every render option on `app`, reading into `ra`.
void declareRenderOptions(CLI::App& app, RenderArgs& ra)
{
    app.add_option("FILE", ra.input, "a volume file or SCENE.json")->required()->type_name("");
    for (const Knob* k : optionKnobs())
        addKnobOption(app, *k, [&ra, k](const std::vector<std::string>& v) { ra.values.push_back({k, v}); });
    const char* integration = kIntegrationGroup;
    app.add_option("--quality", ra.quality,
                   "draft | preview | final | reference: presets from the measured frontier (docs/accuracy.md); options given "
                   "explicitly override them")
        ->type_name("Q")
        ->group(integration);
    app.add_option("--error", ra.error,
                   "pick the cheapest setting whose RMSE, estimated on a sparse sample of the frame's own pixels against "
                   "the exact reference, is at most E; prints what it chose (docs/cli.md)")
        ->type_name("E")
        ->group(integration);
    const char* running = "Running";
    app.add_option("--threads", ra.threads, "worker threads (default: all cores); the image is the same for any N")
        ->type_name("N")
        ->check(CLI::Range(1, 1024))
        ->group(running);
    app.add_flag("--strict", ra.strict, "refuse a grid with NaN, infinite or negative voxels (default: render them as 0)")->group(running);
    app.add_flag("--explain", ra.explain, "print what each ray computes (the plan) and why, then render")->group(running);
    app.add_flag("--dry-run", ra.dryRun, "load and plan as for a render, print --explain's lines, render nothing")->group(running);
    app.add_flag("--json", ra.json, "with --explain or --dry-run: print the plan, view, volume and medium as JSON")->group(running);
    app.add_option("--stats-json", ra.statsJson, "also write the plan, counters and times of the frame as JSON to FILE")
        ->type_name("FILE")
        ->group(running);
    app.add_flag("-q,--quiet", ra.quiet, "no progress bar, warnings or summary line")->group(running);
    app.add_option("--frames", ra.frames,
                   "render frames A to B of a sequence: the frame number goes into FILE's (or the scene's volume files') "
                   "and OUT's run of # (zero-padded to its length) or $F / $F4 (padded to 4), OUT without one gets it "
                   "before the extension; an automatic camera frames the whole sequence, and a chosen medium is chosen once for it "
                   "(docs/cli.md)")
        ->type_name("A-B");
    app.add_flag("--resume", ra.resume, "with --frames: skip the frames whose output file exists (outputs are whole or absent)");
    app.add_option("--frame", ra.onlyFrame,
                   "with --frames A-B: render frame F only, framed and with the medium chosen as for the whole sequence "
                   "(a farm's task)")
        ->type_name("F");
    app.add_option("--sequence-file", ra.sequenceFile,
                   "with --frames: read the sequence's first pass (its box, the medium chosen for it) from FILE, or make it "
                   "and write it there when FILE does not exist, so that tasks of one sequence frame it once (docs/farm.md)")
        ->type_name("FILE");
    app.add_option("--tile", ra.tile,
                   "render part I (0 to N-1) of N bands of rows into an EXR holding that data window of the frame; "
                   "brume merge assembles the parts, equal bit for bit to the whole frame (docs/farm.md)")
        ->type_name("I/N");
    app.add_option("--turntable", ra.turntable,
                   "render N frames around the volume (the camera turned about its up axis through the look-at point, "
                   "360/N degrees apart) to OUT with the frame number before the extension, or in place of a run of #")
        ->type_name("N")
        ->check(CLI::Range(1, 100000))
        ->group(running);
    const char* gpu = "GPU";
    app.add_option("--device", ra.device,
                   "cpu | gpu | gpu:N: the GLSL raycaster on the first usable OpenGL 4.3 device EGL finds, or device N of "
                   "brume info --device (docs/gpu.md)")
        ->type_name("D")
        ->default_str("cpu")
        ->group(gpu);
    app.add_option("--gpu-format", ra.gpuFormat, "r32f | r16f: the atlas's texel format (r16f halves its memory; error in docs/gpu.md)")
        ->type_name("F")
        ->default_str("r32f")
        ->check(CLI::IsMember({"r32f", "r16f"}))
        ->group(gpu);
    app.add_option("--gpu-filter", ra.gpuFilter,
                   "exact | hardware: trilinear values from eight texel reads interpolated in the shader, or from the texture "
                   "unit's filter (faster; 8-bit weights on NVIDIA)")
        ->type_name("F")
        ->default_str("exact")
        ->check(CLI::IsMember({"exact", "hardware"}))
        ->group(gpu);
}

// The GPU options from --device and --gpu-*; nullopt for the CPU.
std::optional<GpuOptions> gpuOptions(const RenderArgs& ra)
{
    if (ra.device == "cpu") {
        if (ra.gpuFormat != "r32f" || ra.gpuFilter != "exact") throw UsageError("--gpu-format and --gpu-filter go with --device gpu");
        return std::nullopt;
    }
    GpuOptions g;
    if (ra.device.rfind("gpu:", 0) == 0) {
        const std::string n = ra.device.substr(4);
        if (n.empty() || n.find_first_not_of("0123456789") != std::string::npos || n.size() > 3)
            throw UsageError("--device: expected cpu, gpu or gpu:N, got '" + ra.device + "'");
        g.device = std::stoi(n);
    } else if (ra.device != "gpu") {
        throw UsageError("--device: expected cpu, gpu or gpu:N, got '" + ra.device + "'");
    }
    g.format = ra.gpuFormat == "r16f" ? GpuFormat::R16F : GpuFormat::R32F;
    g.fetch = ra.gpuFilter == "hardware" ? GpuFetch::Hardware : GpuFetch::Exact;
    return g;
}

// Applies command-line values over the scene's: a --quality preset first, so that explicit options
// override it. Each preset sets every knob; a scene only pays for the knobs its effects use (see
// docs/accuracy.md for the measured frontier behind them).
static void applyOverrides(const RenderArgs& ra, SceneDesc& s, std::optional<int> frame)
{
    if (!ra.quality.empty()) applyQualityPreset(ra.quality, s);
    // A keyframed camera placed by an option stands still at this frame's pose; an --up holds for every key.
    CameraDesc& cam = s.camera;
    if (!cam.keys.empty() && (ra.given("--eye") || ra.given("--look-at") || ra.given("--fov"))) {
        cam = cam.atFrame(frame ? double(*frame) : cam.keys.front().frame);
        cam.keys.clear();
    }
    if (ra.given("--up"))
        for (CameraKey& k : cam.keys) k.up.reset();
    const bool noCache = ra.given("--no-shadow-cache");
    if (ra.given("--shadow-cache") && noCache) throw UsageError("--shadow-cache and --no-shadow-cache contradict each other");
    if (noCache && ra.given("--shadow-cache-stride"))
        throw UsageError("--shadow-cache-stride and --no-shadow-cache contradict each other");
    if (noCache && ra.given("--shadow-cache-build"))
        throw UsageError("--shadow-cache-build and --no-shadow-cache contradict each other");
    const SceneDesc before = s;
    for (const auto& [k, v] : ra.values) applyOption(*k, v, s);
    try {
        validateScene(s);
    } catch (const ValueError& e) {
        // The scene file was valid (its reader checks it): an option made it wrong. The message names the
        // option as typed, not the scene key it sets: the first option after which the scene fails.
        SceneDesc t = before;
        for (const auto& [k, v] : ra.values) {
            applyOption(*k, v, t);
            try {
                validateScene(t);
            } catch (const ValueError& f) {
                std::string name = k->longName(), why = f.what();
                // The scene's messages start with the key: "volumes[0].medium.sigma_a must ...", "camera: ...".
                const size_t key = why.find_first_of(" :");
                if (key != std::string::npos) why = why.substr(why[key] == ':' ? key + 2 : key + 1);
                throw UsageError(name + (v.empty() ? "" : " " + v.back()) + ": " + why);
            }
        }
        throw UsageError(e.what());
    }
    for (size_t i = 0; i < s.volumes.size(); ++i)
        if (!s.volumes[i].medium.velocityGrid.empty() && !s.motionBlur)
            throw UsageError((ra.given("--velocity") ? "--velocity " + s.volumes[i].medium.velocityGrid
                                                     : "volumes[" + std::to_string(i) + "].medium.velocity_grid") +
                             " moves the volume over a shutter, which only motion blur opens: give --motion-blur OPEN,CLOSE too");
}

bool RenderArgs::given(const char* name) const
{
    const Knob* k = findKnob(name);
    for (const auto& [given, v] : values)
        if (given == k) return true;
    return false;
}

bool RenderArgs::fromScene() const
{
    return input.size() >= 5 && input.compare(input.size() - 5, 5, ".json") == 0;
}

SceneDesc sceneFromArgs(const RenderArgs& ra, std::optional<int> frame)
{
    SceneDesc scene;
    if (ra.fromScene()) {
        scene = parseSceneFile(ra.input);
    } else {
        VolumeDesc v;
        v.file = ra.input;
        scene.volumes.push_back(v);
    }
    applyOverrides(ra, scene, frame);
    return scene;
}

LoadOptions loadOptions(const RenderArgs& ra, std::optional<int> frame)
{
    LoadOptions o;
    if (ra.fromScene()) o.sceneFile = ra.input;
    o.strict = ra.strict;
    o.frame = frame;
    // --g is a medium option too, though it gives no coefficient.
    o.defaultLook = !ra.fromScene() && !ra.given("--g");
    o.shadowsGiven = ra.given("--shadow-cache") || ra.given("--no-shadow-cache") || ra.given("--shadow-cache-stride") || ra.given("--shadow-cache-build") ||
                     ra.given("--shadow-step") || !ra.quality.empty();
    return o;
}

} // namespace brume
