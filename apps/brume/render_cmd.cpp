#include "brume/core/error.h"
#include "brume/core/parse.h"
#include "brume/io/image.h"
#include "brume/render/renderer.h"
#include "brume/scene/scene.h"
#include "brume/volume/volume.h"
#include "brume/convert/convert.h"
#include "commands.h"
#include "input_options.h"
#include "render_json.h"
#include "frontier.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <deque>
#include <map>
#include <optional>
#include <thread>

namespace brume {

const char* kRenderHelp =
    "Usage: brume render FILE|SCENE.json -o OUT.exr|OUT.png [options]\n"
    "\n"
    "Renders FILE with a camera that frames it, or the scene described by SCENE.json; options given here\n"
    "override the scene file. FILE is a .vdb file (its first float grid, or --grid NAME; other scalar\n"
    "grids and point grids are read as density) or anything brume convert reads (NanoVDB, NIfTI, NRRD,\n"
    "MRC/CCP4, raw arrays, meshes), converted in memory with the placement convert gives it. .exr is\n"
    "linear RGBA float (premultiplied alpha), .png is 8-bit sRGB with straight alpha.\n"
    "\n"
    "Output and volume:\n"
    "  -o, --output FILE        image to write (.exr or .png); required unless the scene names one\n"
    "  --grid NAME              grid to render (default: the first float grid)\n"
    "  --res WxH                image size in pixels (default 1280x720)\n"
    "  --background R,G,B,A     colour behind the volume, straight alpha (default 0,0,0,0)\n"
    "Camera (default: perspective on +z of the volume's centre, looking at it, whole volume in view):\n"
    "  --camera persp|ortho     projection (default persp)\n"
    "  --eye X,Y,Z              camera position (world units)\n"
    "  --look-at X,Y,Z          point the camera looks at (default: the volume's centre)\n"
    "  --up X,Y,Z               up direction (default 0,1,0)\n"
    "  --fov DEG                horizontal field of view, perspective (default 40)\n"
    "  --ortho-width W          horizontal extent of the view in world units, orthographic\n"
    "Medium:\n"
    "  --sigma-a R,G,B          absorption per unit density per world unit; one number means grey (default 1)\n"
    "  --emission R,G,B         emitted radiance per unit density per world unit (default 0)\n"
    "  --density-scale S        multiplies the grid's values (default 1)\n"
    "  --sigma-s R,G,B          scattering per unit density per world unit (default 0)\n"
    "  --g G                    Henyey-Greenstein asymmetry in [-1, 1] (default 0: isotropic)\n"
    "Lights (given here, they replace the scene file's lights of that kind):\n"
    "  --light DX,DY,DZ[,R,G,B] a directional light shining along D with irradiance R,G,B (default 1);\n"
    "                           repeatable\n"
    "  --env R,G,B              a constant environment of radiance R,G,B, seen behind the volume\n"
    "Integration:\n"
    "  --integrator exact|march exact: closed form per cell along a hierarchical DDA (default);\n"
    "                           march: fixed steps with a jittered start, for comparison\n"
    "  --filter nearest|trilinear  density reconstruction (default trilinear)\n"
    "  --step S                 march step in voxels (default 1)\n"
    "  --bounces N              multiple scattering: scattering events per path (default 0: none)\n"
    "  --spp N                  samples per pixel of the random walks (default 1), stratified\n"
    "  --shadow-cache           directional lights read a per-voxel transmittance cache built once\n"
    "  --shadow-cache-stride S  the cache holds every S-th voxel (1, 2, 4 or 8; default 1), S^3 times cheaper to\n"
    "                           build, interpolated between (implies --shadow-cache)\n"
    "  --quality Q              draft | preview | final | reference: presets from the measured frontier\n"
    "                           (docs/accuracy.md); options given explicitly override them\n"
    "  --error E                pick the cheapest setting whose RMSE on a quarter-size proxy render,\n"
    "                           against a proxy reference, is at most E; prints what it chose\n"
    "  --dry-run                load and plan as for a render, print --explain's lines, render nothing\n"
    "  --json                   with --explain or --dry-run: print the plan, view, volume and medium as JSON\n"
    "  --no-shadow-cache        exact shadow rays even where the scene asks for the cache\n"
    "  --shadow-step S          march shadow rays at S voxels (jittered) instead of integrating them exactly\n"
    "                           (faster; interpolation error instead of exact shadow rays)\n"
    "  --threshold T            stop a ray once its transmittance is below T in every channel (default 1e-6)\n"
    "  --seed N                 seed of the march's jitter (default 0)\n"
    "%INPUT%"
    "Running:\n"
    "  --threads N              worker threads (default: all cores); the image is the same for any N\n"
    "  --strict                 refuse a grid with NaN, infinite or negative voxels (default: render them as 0)\n"
    "  --explain                print what each ray computes (the plan) and why, then render\n"
    "  --stats-json FILE        also write the plan, counters and times of the frame as JSON to FILE\n"
    "  --quiet                  no progress bar, warnings or summary line\n"
    "  -h, --help               this text\n";

namespace {

struct RenderArgs {
    std::string input;
    InputOptions read;       // how FILE (or every volume of a scene, when given) is read
    bool readGiven = false;
    std::map<std::string, std::string> values;  // option name -> text, as given
    std::vector<std::string> lights;             // every --light, in order
    bool quiet = false;
    bool explain = false;
    bool shadowCache = false;
    bool noShadowCache = false;  // overrides a scene's shadow_cache: true
    bool strict = false;
    bool dryRun = false;  // load, plan and explain; render nothing
    bool json = false;    // --explain's output as JSON
};

const char* kValueOptions[] = {"-o",        "--output",     "--grid",       "--res",        "--camera",
                               "--eye",     "--look-at",    "--up",         "--fov",        "--ortho-width",
                               "--sigma-a", "--emission",   "--density-scale", "--background", "--integrator",
                               "--filter",  "--step",       "--threads",    "--seed",       "--threshold",
                               "--sigma-s", "--g",          "--light",      "--env",        "--bounces",
                               "--spp",     "--shadow-step", "--quality", "--error", "--shadow-cache-stride",
                               "--stats-json"};

bool takesValue(const std::string& name)
{
    for (const char* o : kValueOptions)
        if (name == o) return true;
    return false;
}

bool endsWith(const std::string& s, const std::string& tail)
{
    return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

RenderArgs parseArgs(const std::vector<std::string>& args, bool& help)
{
    RenderArgs ra;
    for (size_t i = 0; i < args.size(); ++i) {
        std::string a = args[i];
        if (a == "-h" || a == "--help") { help = true; return ra; }
        if (parseInputOption(args, i, ra.read)) {
            ra.readGiven = true;
            --i;  // the loop steps past the option
            continue;
        }
        if (a == "--quiet" || a == "-q") { ra.quiet = true; continue; }
        if (a == "--explain") { ra.explain = true; continue; }
        if (a == "--dry-run") { ra.explain = ra.dryRun = true; continue; }
        if (a == "--json") { ra.json = true; continue; }
        if (a == "--shadow-cache") { ra.shadowCache = true; continue; }
        if (a == "--no-shadow-cache") { ra.noShadowCache = true; continue; }
        if (a == "--strict") { ra.strict = true; continue; }
        if (a.size() > 1 && a[0] == '-') {
            std::string name = a, value;
            size_t eq = a.find('=');
            bool inline_ = eq != std::string::npos && a.rfind("--", 0) == 0;
            if (inline_) { name = a.substr(0, eq); value = a.substr(eq + 1); }
            if (!takesValue(name)) throw UsageError("render: unknown option '" + name + "' (try 'brume render --help')");
            if (!inline_) {
                if (i + 1 >= args.size()) throw UsageError("render: option " + name + " needs a value");
                value = args[++i];
            }
            if (name == "--output") name = "-o";
            if (name == "--light") ra.lights.push_back(value);
            else ra.values[name] = value;
            continue;
        }
        if (!ra.input.empty()) throw UsageError("render: expected one input, got '" + ra.input + "' and '" + a + "'");
        ra.input = a;
    }
    if (ra.input.empty()) throw UsageError("render: missing input FILE.vdb or SCENE.json");
    return ra;
}

glm::dvec3 toVec(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }

// Applies command-line values over the scene's.
void applyOverrides(const RenderArgs& ra, SceneDesc& s, int& threads)
{
    auto has = [&](const char* k) { return ra.values.count(k) > 0; };
    auto get = [&](const char* k) { return ra.values.at(k); };
    // A preset first, so that explicit options below override it. Each sets every knob; a scene only
    // pays for the knobs its effects use (see docs/accuracy.md for the measured frontier behind them).
    if (has("--quality")) {
        const std::string q = get("--quality");
        IntegratorDesc& g = s.integrator;
        g.type = IntegratorType::Exact;
        g.shadowCacheStride = 1;
        if (q == "draft") { g.filter = Filter::Nearest; g.threshold = 1e-3; g.shadowCache = true; g.shadowCacheStride = 4; g.spp = 4; }
        else if (q == "preview") { g.filter = Filter::Trilinear; g.threshold = 1e-4; g.shadowCache = true; g.shadowCacheStride = 2; g.spp = 16; }
        else if (q == "final") { g.filter = Filter::Trilinear; g.threshold = 1e-6; g.shadowCache = false; g.spp = 256; }
        else if (q == "reference") { g.filter = Filter::Trilinear; g.threshold = 0; g.shadowCache = false; g.spp = 1024; }
        else throw UsageError("--quality: expected draft, preview, final or reference, got '" + q + "'");
    }
    if (has("-o")) s.film.output = get("-o");
    if (has("--res")) {
        auto r = parseResolution(get("--res"), "--res");
        s.camera.width = r[0];
        s.camera.height = r[1];
    }
    if (has("--background")) {
        auto v = parseList(get("--background"), "--background");
        if (v.size() != 4) throw UsageError("--background: expected R,G,B,A");
        s.film.background = {v[0], v[1], v[2], v[3]};
    }
    if (has("--camera")) {
        std::string c = get("--camera");
        if (c == "persp" || c == "perspective") s.camera.type = CameraType::Perspective;
        else if (c == "ortho" || c == "orthographic") s.camera.type = CameraType::Orthographic;
        else throw UsageError("--camera: expected persp or ortho, got '" + c + "'");
    }
    if (has("--eye")) s.camera.eye = toVec(parseVec3(get("--eye"), "--eye"));
    if (has("--look-at")) s.camera.lookAt = toVec(parseVec3(get("--look-at"), "--look-at"));
    if (has("--up")) s.camera.up = toVec(parseVec3(get("--up"), "--up"));
    if (has("--fov")) s.camera.fovDeg = parseNumber(get("--fov"), "--fov");
    if (has("--ortho-width")) s.camera.orthoWidth = parseNumber(get("--ortho-width"), "--ortho-width");
    if (s.volumes.empty() && (has("--grid") || has("--sigma-a") || has("--emission") || has("--density-scale") ||
                              has("--sigma-s") || has("--g")))
        throw UsageError("render: the scene has no volume for the medium options");
    for (VolumeDesc& v : s.volumes) {
        if (ra.readGiven) v.read = ra.read;
        if (has("--grid")) v.grid = get("--grid");
        if (has("--sigma-a")) v.medium.sigmaA = toVec(parseColor(get("--sigma-a"), "--sigma-a"));
        if (has("--emission")) v.medium.emission = toVec(parseColor(get("--emission"), "--emission"));
        if (has("--density-scale")) v.medium.densityScale = parseNumber(get("--density-scale"), "--density-scale");
        if (has("--sigma-s")) v.medium.sigmaS = toVec(parseColor(get("--sigma-s"), "--sigma-s"));
        if (has("--g")) v.medium.g = parseNumber(get("--g"), "--g");
        if (has("--sigma-a") || has("--emission") || has("--density-scale") || has("--sigma-s")) v.medium.coefficientsGiven = true;
    }
    auto replaceLights = [&](bool environment) {
        std::vector<LightDesc> kept;
        for (const LightDesc& l : s.lights)
            if ((l.type == LightDesc::Type::Environment) != environment) kept.push_back(l);
        s.lights = kept;
    };
    if (!ra.lights.empty()) {
        replaceLights(false);
        for (const std::string& text : ra.lights) {
            auto v = parseList(text, "--light");
            if (v.size() != 3 && v.size() != 6) throw UsageError("--light: expected DX,DY,DZ or DX,DY,DZ,R,G,B, got '" + text + "'");
            LightDesc l;
            l.direction = {v[0], v[1], v[2]};
            if (v.size() == 6) l.color = {v[3], v[4], v[5]};
            s.lights.push_back(l);
        }
    }
    if (has("--env")) {
        replaceLights(true);
        LightDesc l;
        l.type = LightDesc::Type::Environment;
        l.color = toVec(parseColor(get("--env"), "--env"));
        s.lights.push_back(l);
    }
    if (has("--integrator")) {
        std::string t = get("--integrator");
        if (t == "exact") s.integrator.type = IntegratorType::Exact;
        else if (t == "march") s.integrator.type = IntegratorType::March;
        else throw UsageError("--integrator: expected exact or march, got '" + t + "'");
    }
    if (has("--filter")) {
        std::string f = get("--filter");
        if (f == "nearest") s.integrator.filter = Filter::Nearest;
        else if (f == "trilinear") s.integrator.filter = Filter::Trilinear;
        else throw UsageError("--filter: expected nearest or trilinear, got '" + f + "'");
    }
    if (has("--step")) s.integrator.step = parseNumber(get("--step"), "--step");
    if (has("--threshold")) s.integrator.threshold = parseNumber(get("--threshold"), "--threshold");
    if (has("--seed")) s.integrator.seed = uint64_t(parseInteger(get("--seed"), "--seed", 0, 9007199254740991L));
    if (ra.shadowCache && ra.noShadowCache) throw UsageError("--shadow-cache and --no-shadow-cache contradict each other");
    if (ra.shadowCache) s.integrator.shadowCache = true;
    if (ra.noShadowCache) s.integrator.shadowCache = false;
    if (has("--shadow-cache-stride")) {
        long st = parseInteger(get("--shadow-cache-stride"), "--shadow-cache-stride", 1, 8);
        if (8 % st) throw UsageError("--shadow-cache-stride: expected 1, 2, 4 or 8, got " + std::to_string(st));
        if (ra.noShadowCache) throw UsageError("--shadow-cache-stride and --no-shadow-cache contradict each other");
        s.integrator.shadowCache = true;
        s.integrator.shadowCacheStride = int(st);
    }
    if (has("--shadow-step")) s.integrator.shadowStep = parseNumber(get("--shadow-step"), "--shadow-step");
    if (has("--bounces")) s.integrator.bounces = int(parseInteger(get("--bounces"), "--bounces", 0, 1000));
    if (has("--spp")) s.integrator.spp = int(parseInteger(get("--spp"), "--spp", 1, 1 << 20));
    if (has("--threads")) threads = int(parseInteger(get("--threads"), "--threads", 1, 1024));
    try {
        validateScene(s);
    } catch (const ValueError& e) {
        throw UsageError(e.what());
    }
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

// --error TARGET: measures the frontier's settings on a proxy (a quarter of the width and height, at
// least 16 pixels) against a proxy reference, picks the cheapest whose RMSE is at or below TARGET, and
// renders the frame with it. When none is, the reference's own settings are used.
int renderToErrorTarget(const std::vector<std::string>& args, const RenderArgs& ra)
{
    double target = parseNumber(ra.values.at("--error"), "--error");
    if (!(target > 0)) throw UsageError("--error: expected a positive RMSE, got '" + ra.values.at("--error") + "'");
    if (ra.values.count("--quality")) throw UsageError("--error and --quality choose the same settings; give one");
    std::vector<std::string> rest;  // the user's options without the input, -o, --res and --error
    int w = 1280, h = 720;
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string& a = args[i];
        std::string name = a.substr(0, a.find('='));
        bool inlineValue = a.find('=') != std::string::npos && a.rfind("--", 0) == 0;
        if (a == ra.input) continue;
        if (name == "-o" || name == "--output" || name == "--res" || name == "--error" || name == "--stats-json") {
            if (name == "--res") {
                auto r = parseResolution(inlineValue ? a.substr(a.find('=') + 1) : args[i + 1], "--res");
                w = r[0];
                h = r[1];
            }
            if (!inlineValue) ++i;
            continue;
        }
        if (a == "--quiet" || a == "-q" || a == "--explain" || a == "--dry-run" || a == "--json") continue;
        rest.push_back(a);
    }
    if (!ra.values.count("--res") && endsWith(ra.input, ".json")) {
        SceneDesc sd = parseSceneFile(ra.input);
        w = sd.camera.width;
        h = sd.camera.height;
    }
    const int pw = std::max(16, w / 4), ph = std::max(16, h / 4);
    const std::string proxy = std::to_string(pw) + "x" + std::to_string(ph);
    // The proxy renders' folder, removed however this ends.
    struct Folder {
        std::string path;
        ~Folder()
        {
            std::error_code ec;
            std::filesystem::remove_all(path, ec);
        }
    } folder;
    {
        const char* tmp = std::getenv("TMPDIR");
        std::string t = std::string(tmp && *tmp ? tmp : "/tmp") + "/brume-error-XXXXXX";
        if (!mkdtemp(t.data())) throw IoError("--error: cannot make a temporary folder");
        folder.path = t;
    }
    const std::string& dir = folder.path;
    std::vector<std::string> chosen;
    std::string why;
    {
        SceneProbe p = probeScene(ra.input, rest, proxy, dir);
        Reference ref = renderReference(ra.input, rest, p, 256, proxy, dir);
        // Each setting's time on the frame is predicted from its proxy: what grows with the pixel count
        // scaled by the ratio of pixel counts, plus what does not (a transmittance cache's build). The
        // proxy is timed twice and the faster run kept (proxy renders are short and timings noisy);
        // among the settings within 10% of the fastest prediction that meet the target, the most
        // accurate wins.
        struct Try { const Setting* s; double secs, err; };
        std::vector<Try> fit;
        std::vector<Setting> settings = frontierSettings(p, 256);
        const double scale = double(w) * double(h) / (double(pw) * double(ph));
        for (const Setting& s : settings) {
            std::string path = dir + "/proxy.exr";
            double fixed = 0, fixed2 = 0;
            double secs = renderTimed(ra.input, rest, s.args, proxy, path, &fixed);
            double again = renderTimed(ra.input, rest, s.args, proxy, path, &fixed2);
            if (again < secs) {
                secs = again;
                fixed = fixed2;
            }
            double predicted = fixed + (secs - fixed) * scale;
            double err = compareImages(ref.image, readExr(path)).rmse;
            std::remove(path.c_str());
            if (err <= target) fit.push_back({&s, predicted, err});
        }
        double fastest = 1e300;
        for (const Try& t : fit) fastest = std::min(fastest, t.secs);
        const Try* pick = nullptr;
        for (const Try& t : fit)
            if (t.secs <= 1.1 * fastest && (!pick || t.err < pick->err)) pick = &t;
        if (pick) {
            chosen = pick->s->args;
            char line[256];
            std::snprintf(line, sizeof line, "%s, %s (proxy %s: RMSE %.3g; predicted %.3g s for the frame", pick->s->method.c_str(),
                          pick->s->label.c_str(), proxy.c_str(), pick->err, pick->secs);
            why = line;
        }
        why += "; " + std::to_string(settings.size()) + " settings measured)";
        if (chosen.empty()) {
            chosen = {"--quality", "reference"};
            why = "the reference's settings: no setting reached RMSE " + ra.values.at("--error") + " on the proxy " + proxy;
        }
    }
    if (!ra.quiet) std::fprintf(stderr, "brume: --error %s: %s\n", ra.values.at("--error").c_str(), why.c_str());
    std::vector<std::string> again;
    for (size_t i = 0; i < args.size(); ++i) {
        std::string name = args[i].substr(0, args[i].find('='));
        if (name == "--error") {
            if (args[i].find('=') == std::string::npos) ++i;
            continue;
        }
        again.push_back(args[i]);
    }
    again.insert(again.end(), chosen.begin(), chosen.end());
    return renderCommand(again);
}

} // namespace

int renderCommand(const std::vector<std::string>& args)
{
    bool help = false;
    RenderArgs ra = parseArgs(args, help);
    if (help) {
        std::string text = kRenderHelp;
        text.replace(text.find("%INPUT%"), 7, kInputOptionsHelp);
        std::fputs(text.c_str(), stdout);
        return 0;
    }
    setLibraryWarnings(!ra.quiet);
    if (ra.json && !ra.explain) throw UsageError("--json goes with --explain or --dry-run");
    if (ra.values.count("--error")) return renderToErrorTarget(args, ra);
    SceneDesc scene;
    if (endsWith(ra.input, ".json")) {
        scene = parseSceneFile(ra.input);
    } else {
        VolumeDesc v;
        v.file = ra.input;
        scene.volumes.push_back(v);
    }
    int threads = 0;
    applyOverrides(ra, scene, threads);
    if (scene.film.output.empty()) throw UsageError("render: missing -o OUT.exr|OUT.png");
    checkWritable(scene.film.output);

    // A volume named by a scene: its errors say which scene entry named it. Every grid read (densities,
    // emission, temperature, colour) is checked for voxels that are not a density: refused with --strict,
    // otherwise counted for one warning line.
    const bool fromScene = endsWith(ra.input, ".json");
    SanitizeReport bad;
    std::string badGrids;
    auto screen = [&](Volume v) {
        const SanitizeReport& s = v.sanitized;
        if (ra.strict && s.total())
            throw IoError(v.file + ": grid '" + v.gridName + "' has " + std::to_string(s.total()) +
                          " voxels that are not a density (" + std::to_string(s.nan) + " NaN, " + std::to_string(s.infinite) +
                          " infinite, " + std::to_string(s.negative) + " negative; --strict)");
        if (s.total()) {
            bad.nan += s.nan;
            bad.infinite += s.infinite;
            bad.negative += s.negative;
            badGrids += (badGrids.empty() ? "" : ", ") + v.file + " '" + v.gridName + "'";
        }
        return v;
    };
    auto load = [&](size_t i, const std::string& grid) {
        try {
            return screen(readVolume(scene.volumes[i].file, grid, scene.volumes[i].read));
        } catch (const IoError& e) {
            if (!fromScene) throw;
            throw IoError(ra.input + ": volumes[" + std::to_string(i) + "]: " + e.what());
        }
    };
    std::optional<Volume> vol;
    MediumDesc medium;
    if (!scene.volumes.empty()) {
        vol = load(0, scene.volumes[0].grid);
        medium = scene.volumes[0].medium;
        if (!ra.quiet) {
            for (const std::string& n : vol->notes) std::fprintf(stderr, "brume: %s\n", n.c_str());
            if (!vol->tree.hasDensity())
                std::fprintf(stderr, "brume: note: %s: grid '%s' holds no density; the image is the background\n",
                             vol->file.c_str(), vol->gridName.c_str());
            if (vol->levelSetConverted)
                std::fprintf(stderr, "brume: note: %s: grid '%s' is a level set; rendering its interior as density 1\n",
                             vol->file.c_str(), vol->gridName.c_str());
        }
    }

    // Further volumes, each with its own medium (the first is `vol`).
    std::deque<Volume> others;
    for (size_t i = 1; i < scene.volumes.size(); ++i) others.push_back(load(i, scene.volumes[i].grid));

    const CameraDesc& cd = scene.camera;
    Camera cam;
    glm::dvec3 lo(-0.5), hi(0.5);
    if (vol) vol->densityBoundsWorld(scene.integrator.filter == Filter::Trilinear, lo, hi);
    for (const Volume& v : others) {
        glm::dvec3 a, b;
        v.densityBoundsWorld(scene.integrator.filter == Filter::Trilinear, a, b);
        lo = glm::min(lo, a);
        hi = glm::max(hi, b);
    }
    cam = frameBox(lo, hi, cd.type, cd.fovDeg, cd.width, cd.height);
    if (cd.lookAt) cam.lookAt = *cd.lookAt;
    if (cd.eye) cam.eye = *cd.eye;
    cam.up = cd.up;
    if (cd.orthoWidth) cam.orthoWidth = *cd.orthoWidth;
    try {
        cam.prepare();
    } catch (const ValueError& e) {
        throw UsageError(e.what());
    }

    // A file with no medium, light or scene: the default look (a key light and a sky fill, with the
    // transmittance cache at every 4th voxel unless a shadow option says otherwise). A medium that gives no
    // coefficient: coefficients chosen from the volume. Both are said by --explain and in a note.
    const bool defaultLook = !fromScene && vol && !medium.coefficientsGiven && !ra.values.count("--g") &&
                             scene.lights.empty();
    std::vector<std::string> chosenLines;
    if (defaultLook) {
        scene.lights.push_back(defaultKeyLight(cam));
        const bool shadowOption = ra.shadowCache || ra.noShadowCache || ra.values.count("--shadow-cache-stride") ||
                                  ra.values.count("--shadow-step") || ra.values.count("--quality");
        if (!shadowOption) {
            scene.integrator.shadowCache = true;
            scene.integrator.shadowCacheStride = 4;
        }
        chosenLines.push_back("look: default (a file, and no medium, light or scene given): a key light from the upper left of "
                              "the view and a sky fill scattered without shadows; give --sigma-a, --light or a scene for your own");
    }
    auto choose = [&](MediumDesc& m, const Volume& v, size_t i) {
        if (m.coefficientsGiven) return;
        ChosenCoefficients c = chooseCoefficients(v, scene.integrator.filter == Filter::Trilinear, !scene.lights.empty() || defaultLook);
        if (!(c.sigmaT > 0.0)) return;
        m.sigmaA = glm::dvec3(c.sigmaA);
        m.sigmaS = glm::dvec3(c.sigmaS);
        if (defaultLook) m.emission = m.sigmaS * kSkyFill;
        char b[320];
        std::snprintf(b, sizeof b,
                      "medium%s: chosen from the volume (no coefficient given): sigma_a %.4g, sigma_s %.4g per unit density "
                      "per world unit, an optical depth of %g across its %.4g-unit box at its mean density %.4g",
                      scene.volumes.size() > 1 ? ("[" + std::to_string(i) + "]").c_str() : "", c.sigmaA, c.sigmaS, kChosenDepth,
                      c.extent, c.meanDensity);
        chosenLines.push_back(b);
    };
    if (vol) {
        choose(medium, *vol, 0);
        scene.volumes[0].medium = medium;
    }
    for (size_t i = 0; i < others.size(); ++i) choose(scene.volumes[i + 1].medium, others[i], i + 1);

    RenderOptions opts;
    opts.threads = threads;
    opts.progress = !ra.quiet;
    // The grids each medium names live in that volume's file; each keeps its own tree and transform.
    LoadedScene loaded;
    loaded.lights = scene.lights;
    loaded.integrator = scene.integrator;
    std::deque<Volume> grids;
    std::deque<ColorGrid> colors;
    for (size_t i = 0; i < scene.volumes.size(); ++i) {
        const VolumeDesc& vd = scene.volumes[i];
        const MediumDesc& md = vd.medium;
        SceneVolume sv{i == 0 ? &*vol : &others[i - 1], md};
        const bool named = !md.emissionGrid.empty() || !md.temperatureGrid.empty() || !md.colorGrid.empty();
        if (named && inputFormat(vd.file, vd.read.from) != "vdb")
            throw UsageError("emission, temperature and colour grids are further grids of a .vdb file; " + vd.file + " is not one");
        if (!md.emissionGrid.empty()) sv.emission = &grids.emplace_back(load(i, md.emissionGrid));
        if (!md.temperatureGrid.empty()) sv.temperature = &grids.emplace_back(load(i, md.temperatureGrid));
        const bool lit = !scene.lights.empty() && glm::any(glm::greaterThan(md.sigmaS, glm::dvec3(0.0)));
        if (!md.colorGrid.empty() && lit) {
            ColorGrid& cg = colors.emplace_back();
            int k = 0;
            for (Volume& c : loadVectorComponents(vd.file, md.colorGrid)) cg.component[k++] = &grids.emplace_back(screen(std::move(c)));
            sv.color = &cg;
        }
        loaded.volumes.push_back(sv);
    }
    RenderPlan plan;
    try {
        plan = makePlan(loaded);
    } catch (const ValueError& e) {
        throw UsageError(e.what());
    }
    if (!ra.quiet && !ra.explain)
        for (const std::string& line : chosenLines) std::fprintf(stderr, "brume: note: %s\n", line.c_str());
    if (bad.total() && !ra.quiet)
        std::fprintf(stderr, "brume: warning: %zu voxels are not a density (%zu NaN, %zu infinite, %zu negative) in %s; rendered as 0\n",
                     bad.total(), bad.nan, bad.infinite, bad.negative, badGrids.c_str());
    FrameFacts facts{&cam, vol ? &*vol : nullptr, scene.volumes.size(), &medium, &plan, chosenLines};
    if (ra.explain && ra.json) {
        std::printf("%s\n", planJson(facts).c_str());
    } else if (ra.explain) {
        for (const std::string& line : chosenLines) std::printf("plan: %s\n", line.c_str());
        for (const std::string& line : plan.explain) std::printf("plan: %s\n", line.c_str());
        // The view and the first volume's voxel, exactly, so that other tools (brume bench --peer) can match them.
        std::printf("camera: %s eye %.17g,%.17g,%.17g look_at %.17g,%.17g,%.17g up %.17g,%.17g,%.17g fov %.17g ortho_width %.17g\n",
                    cam.type == CameraType::Perspective ? "persp" : "ortho", cam.eye.x, cam.eye.y, cam.eye.z, cam.lookAt.x,
                    cam.lookAt.y, cam.lookAt.z, cam.up.x, cam.up.y, cam.up.z, cam.fovDeg, cam.orthoWidth);
        if (vol) {
            std::printf("volume: %s grid '%s' voxel size %.17g,%.17g,%.17g volumes %zu\n", vol->file.c_str(),
                        vol->gridName.c_str(), vol->voxelSize.x, vol->voxelSize.y, vol->voxelSize.z, scene.volumes.size());
            const Volume::LoadTimes& lt = vol->loadTimes;
            std::printf("load: read %.3f s, tree built %.3f s (%zu leaves, %.1f MB)%s\n", lt.read, lt.build,
                        vol->tree.leaves.size(), double(vol->tree.memoryBytes()) / 1e6,
                        lt.isolated ? ", both in a child process that handed the tree over in shared memory" : "");
            const glm::dvec3 &a = medium.sigmaA, &e = medium.emission;
            std::printf("medium: sigma_a %.17g,%.17g,%.17g density_scale %.17g emission %.17g,%.17g,%.17g g %.17g\n", a.x, a.y,
                        a.z, medium.densityScale, e.x, e.y, e.z, medium.g);
        }
    }
    if (ra.dryRun) return 0;
    RenderStats stats;
    Image img = renderFrame(cam, plan, scene.film, opts, stats);
    writeImage(scene.film.output, img);
    const int nThreads = threads > 0 ? threads : int(std::max(1u, std::thread::hardware_concurrency()));
    if (ra.values.count("--stats-json"))
        writeStatsJson(ra.values.at("--stats-json"), facts, stats, img.width, img.height, nThreads, scene.film.output);
    if (!ra.quiet) {
        std::string samples = scene.integrator.type == IntegratorType::March
                                  ? ", " + human(double(stats.samples)) + " samples"
                                  : std::string();
        samples += ", " + human(double(stats.shadowRays)) + " shadow rays, " + human(double(stats.inscatter)) +
                   " scatter events, " + human(double(stats.emissionLookups)) + " emission lookups, " +
                   human(double(stats.colorLookups)) + " colour lookups";
        if (stats.inscatterLimited)
            samples += ", " + human(double(stats.inscatterLimited)) + " in-scattering pieces at the refinement limit";
        if (stats.cacheRays)
            samples += " (+" + human(double(stats.cacheRays)) + " building the transmittance cache in " +
                       std::to_string(stats.cacheSeconds).substr(0, 5) + " s)";
        std::fprintf(stderr, "brume: %dx%d in %.3f s (%d threads): %s rays, %s cells (%s cells/s)%s -> %s\n",
                     img.width, img.height, stats.seconds, nThreads, human(double(stats.rays)).c_str(),
                     human(double(stats.cells)).c_str(), human(double(stats.cells) / std::max(stats.seconds, 1e-9)).c_str(),
                     samples.c_str(), scene.film.output.c_str());
    }
    return 0;
}

} // namespace brume
