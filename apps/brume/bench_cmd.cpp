// brume bench: renders a scene with each method and setting its effects call for, times each, and
// measures its error against a converged reference; writes frontier.csv, frontier.md and frontier.svg.
// --peer adds OpenVDB's vdb_render; --scaling measures how time grows with image size, occupancy, grid
// size and threads.
#include "commands.h"
#include "cli.h"
#include "frontier.h"
#include "svg_plot.h"
#include "brume/core/error.h"
#include "brume/core/parse.h"
#include "brume/volume/builder.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <sys/stat.h>
#include <thread>
#include <unistd.h>

namespace brume {


namespace {

const char* kBenchAbout =
    "brume bench FILE.vdb|SCENE.json [options] [render options]: FILE comes first.\n"
    "\n"
    "Renders the scene with every method and setting its effects call for, times each render (as brume\n"
    "render reports it, without loading), and measures its error against a converged reference. Writes\n"
    "frontier.csv, frontier.md and frontier.svg (error against time, both logarithmic) into the output folder.\n"
    "\n"
    "  Methods: no lights: exact nearest, exact trilinear, march at steps 4, 2, 1, 0.5, 0.25, 0.125 voxels;\n"
    "  single scattering: exact shadows, the transmittance cache, shadows marched at the same steps;\n"
    "  random walks (--bounces > 0): 1, 4, 16, ... spp up to --max-spp.\n"
    "  Reference: exact trilinear without early termination (exact shadows); random walks: 4 x --max-spp\n"
    "  samples as two independent halves, whose difference estimates the reference's own error.\n"
    "  Errors: RMSE and largest absolute error over RGBA, share of pixels off by more than 1/255.\n"
    "\n"
    "Any option that is not bench's own is passed to every render (for example --sigma-a 4, --light ...,\n"
    "--threads 2); see brume render --help.\n";

struct BenchArgs {
    std::string input, out = "out/bench", res = "320x180";
    int maxSpp = 1024;
    bool peer = false, scaling = false, quiet = false;
    std::vector<std::string> pass;
};

// FILE comes first; what follows is bench's own options and, passed to every render as given, the rest.
bool parseBenchArgs(const std::vector<std::string>& args, BenchArgs& b)
{
    CLI::App app(kBenchAbout, "brume bench");
    setUpCommand(app);
    app.allow_extras();
    const char* g = "Options";
    app.add_option("--out", b.out, "output folder")->type_name("DIR")->default_str("out/bench")->group(g);
    app.add_option_function<std::string>("--res", [&b](const std::string& v) {
           parseResolution(v, "--res");
           b.res = v;
       }, "image size of every render")
        ->type_name("WxH")
        ->default_str("320x180")
        ->group(g);
    app.add_option("--max-spp", b.maxSpp, "largest spp on the random-walk curve")
        ->type_name("N")
        ->check(CLI::Range(1, 1 << 16))
        ->default_str("1024")
        ->group(g);
    app.add_flag("--peer", b.peer,
                 "add OpenVDB's vdb_render (when on PATH) at steps 4 to 0.25, matched camera and absorption, its alpha measured "
                 "against the same reference (scenes without lights)")
        ->group(g);
    app.add_flag("--scaling", b.scaling,
                 "instead: time against image size (4 sizes), occupancy (sparse blobs at 4 fill ratios), grid size at constant "
                 "occupancy (4 sizes) and threads (1 and 2); writes scaling.csv, scaling.md and scaling-*.svg")
        ->group(g);
    app.add_flag("-q,--quiet", b.quiet, "no progress lines")->group(g);
    std::vector<std::string> rest = args;
    const bool wantsHelp = !args.empty() && (args[0] == "-h" || args[0] == "--help");
    if (!wantsHelp) {
        if (args.empty() || args[0].empty() || args[0][0] == '-') throw UsageError("bench: FILE.vdb or SCENE.json comes first");
        b.input = args[0];
        rest.erase(rest.begin());
    }
    if (!parseCommand(app, "bench", rest)) return false;
    b.pass = app.remaining();
    for (const std::string& a : b.pass) {
        const std::string name = a.substr(0, a.find('='));
        if (name == "-o" || name == "--output" || name == "--explain")
            throw UsageError("bench: " + a + " is not a bench option (use --out DIR)");
    }
    return true;
}

void makeFolder(const std::string& dir)
{
    std::string part;
    for (size_t i = 0; i <= dir.size(); ++i) {
        if (i == dir.size() || dir[i] == '/') {
            if (!part.empty()) mkdir(part.c_str(), 0755);
        }
        if (i < dir.size()) part += dir[i];
    }
    struct stat st{};
    if (stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) throw IoError(dir + ": cannot make the output folder");
}

// Whole or absent, like images.
void writeText(const std::string& path, const std::string& text)
{
    std::string tmp = path + ".tmp";
    {
        std::ofstream out(tmp);
        out << text;
        out.flush();
        if (!out) {
            std::remove(tmp.c_str());
            throw IoError(path + ": cannot write");
        }
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
        std::remove(tmp.c_str());
        throw IoError(path + ": cannot write");
    }
}

std::string g3(double v)
{
    char b[32];
    std::snprintf(b, sizeof b, "%.3g", v);
    return b;
}

bool onTerminal() { return isatty(STDERR_FILENO) != 0; }

void progress(const BenchArgs& b, const std::string& line)
{
    if (!b.quiet && onTerminal()) std::fprintf(stderr, "bench: %s\n", line.c_str());
}

std::string passedThreads(const BenchArgs& b)
{
    for (size_t i = 0; i + 1 < b.pass.size(); ++i)
        if (b.pass[i] == "--threads") return b.pass[i + 1];
    return "0";
}

// vdb_render on the same file and view: its coefficients are per index-space step, so absorb is sigma_a
// x density scale x voxel size; -scatter 0 and a huge -shadowstep leave only absorption (it always marches a
// shadow ray per sample). Its alpha is 1 minus the transmittance of the trilinear density, the quantity
// brume's reference computes exactly, so its error is measured on alpha against that reference.
std::vector<Measured> runPeer(const BenchArgs& b, const SceneProbe& p, const Image& ref, std::vector<std::string>& notes)
{
    std::vector<Measured> out;
    std::string log;
    if (runProgram({"vdb_render", "-version"}, log) == 127) {
        notes.push_back("--peer: vdb_render is not installed (Debian: libopenvdb-tools); no peer curve");
        return out;
    }
    if (p.scattering || p.multiple || p.emission) {
        notes.push_back("--peer: only for scenes without lights or emission (vdb_render's lighting has no phase function "
                        "and no emission; its lit model is compared in scripts/bench-lit); no peer curve");
        return out;
    }
    if (p.volumes != 1 || p.cameraType != "persp" || !p.greySigma) {
        notes.push_back("--peer: needs one volume, a perspective camera and a grey sigma_a; no peer curve");
        return out;
    }
    auto exact = [](double v) {
        char s[40];
        std::snprintf(s, sizeof s, "%.17g", v);
        return std::string(s);
    };
    auto tri = [&](const double* v) { return exact(v[0]) + "," + exact(v[1]) + "," + exact(v[2]); };
    const std::string& wh = b.res;
    double absorb = p.sigmaA * p.densityScale * p.voxelSize;
    // Its default cutoff (0.005: density below it is skipped, and a ray stops when its transmittance is below
    // it) is an approximation its own model does not need; with -cutoff 0 it converges to the same answer.
    for (const char* cutoff : {"0.005", "0"}) {
        for (double step : {4.0, 2.0, 1.0, 0.5, 0.25}) {
            std::string path = b.out + "/peer-step" + g3(step) + "-cutoff" + cutoff + ".exr";
            std::vector<std::string> argv{"vdb_render", p.volumeFile, path, "-res", wh, "-translate", tri(p.eye), "-lookat",
                                          tri(p.lookAt), "-up", tri(p.up), "-fov", exact(p.fov), "-absorb", exact(absorb),
                                          "-scatter", "0", "-step", g3(step), "-shadowstep", "1e9", "-cutoff", cutoff,
                                          "-cpus", passedThreads(b), "-name", p.grid, "-v"};
            if (runProgram(argv, log) != 0) {
                notes.push_back("--peer: vdb_render failed at step " + g3(step) + ": " + log.substr(0, log.find('\n')));
                continue;
            }
            // "ray-tracing ... completed in S sec" (its render, not its load).
            size_t at = log.find("ray-tracing");
            at = at == std::string::npos ? at : log.find("completed in ", at);
            double seconds = at == std::string::npos ? -1 : std::atof(log.c_str() + at + 13);
            Measured m;
            m.setting = {std::string("vdb_render -cutoff ") + cutoff + " (alpha)", "step " + g3(step), 1 / step, {}};
            m.seconds = seconds;
            ImageError e = compareImages(ref, readExr(path));
            std::remove(path.c_str());
            m.error = e;
            m.error.rmse = e.rmseAlpha;  // the measure this curve is plotted with
            m.error.maxAbs = e.maxAlpha;
            out.push_back(m);
            progress(b, std::string("vdb_render -cutoff ") + cutoff + " step " + g3(step) + ": " + g3(seconds) +
                            " s, alpha RMSE " + g3(e.rmseAlpha));
        }
    }
    return out;
}

int frontier(const BenchArgs& b)
{
    SceneProbe p = probeScene(b.input, b.pass, b.res, b.out);
    progress(b, "reference...");
    Reference ref = renderReference(b.input, b.pass, p, b.maxSpp, b.res, b.out);
    std::vector<Setting> settings = frontierSettings(p.scattering, p.multiple, p.layers, b.maxSpp);
    std::vector<Measured> rows;
    for (size_t i = 0; i < settings.size(); ++i) {
        const Setting& s = settings[i];
        std::string path = b.out + "/" + std::to_string(i) + ".exr";
        Measured m;
        m.setting = s;
        m.seconds = renderTimed(b.input, b.pass, s.change.args(), b.res, path);
        m.error = compareImages(ref.image, readExr(path));
        std::remove(path.c_str());
        rows.push_back(m);
        progress(b, "[" + std::to_string(i + 1) + "/" + std::to_string(settings.size()) + "] " + s.method + " " + s.label + ": " +
                        g3(m.seconds) + " s, RMSE " + g3(m.error.rmse));
    }
    std::vector<std::string> notes;
    if (b.peer) {
        std::vector<Measured> peer = runPeer(b, p, ref.image, notes);
        rows.insert(rows.end(), peer.begin(), peer.end());
    }

    std::ostringstream csv, md;
    csv << "method,setting,effort,seconds,rmse,max_abs,over_1_255,rmse_alpha,max_alpha\n";
    csv << "reference,\"" << ref.how << "\",," << ref.seconds << "," << ref.selfError << ",,,,\n";
    md << "# Accuracy against time: " << b.input << "\n\n"
       << "Image " << b.res << "; times are the render as brume (or vdb_render) reports it, without loading the file.\n"
       << "Reference: " << ref.how << "; " << g3(ref.seconds) << " s; its own RMSE: "
       << (p.multiple ? g3(ref.selfError) + " (half the RMSE between its halves)" : std::string("0 up to float rounding"))
       << ".\n\n| method | setting | seconds | RMSE | max abs | pixels > 1/255 |\n|---|---|---|---|---|---|\n";
    for (const Measured& m : rows) {
        csv << m.setting.method << "," << m.setting.label << "," << m.setting.effort << "," << m.seconds << "," << m.error.rmse << ","
            << m.error.maxAbs << "," << m.error.over255 << "," << m.error.rmseAlpha << "," << m.error.maxAlpha << "\n";
        md << "| " << m.setting.method << " | " << m.setting.label << " | " << g3(m.seconds) << " | " << g3(m.error.rmse) << " | "
           << g3(m.error.maxAbs) << " | " << g3(100 * m.error.over255) << "% |\n";
    }
    for (const std::string& n : notes) md << "\n" << n << "\n";
    std::vector<PlotSeries> series;
    std::map<std::string, size_t> index;
    for (const Measured& m : rows) {
        if (!index.count(m.setting.method)) {
            index[m.setting.method] = series.size();
            series.push_back({m.setting.method, {}});
        }
        series[index[m.setting.method]].points.push_back({m.seconds, m.error.rmse});
    }
    for (PlotSeries& s : series) std::sort(s.points.begin(), s.points.end());
    PlotSpec spec{"Error against time: " + b.input.substr(b.input.rfind('/') + 1) + " (" + b.res + ")", "render seconds",
                  "RMSE over RGBA against the reference", ref.seconds, "reference"};
    writeText(b.out + "/frontier.csv", csv.str());
    writeText(b.out + "/frontier.md", md.str());
    writeText(b.out + "/frontier.svg", logLogSvg(spec, series));
    for (const std::string& n : notes) std::fprintf(stderr, "brume: note: %s\n", n.c_str());
    if (!b.quiet) std::fputs(md.str().c_str(), stdout);
    return 0;
}

// Sparse blobs in an n^3 region, spheres of radius n/32 placed at random until `fill` of the region's
// voxels are active: the same structure at any size.
void writeBlobs(const std::string& path, int n, double fill)
{
    GridBuilder g(1.0 / n);
    std::mt19937 rng(7);
    int r = std::max(2, n / 32);
    std::uniform_int_distribution<int> pos(r, n - 1 - r);
    double target = fill * double(n) * n * n, placed = 0, ball = 4.18879 * r * r * r;
    while (placed < target) {
        int cx = pos(rng), cy = pos(rng), cz = pos(rng);
        for (int x = -r; x <= r; ++x)
            for (int y = -r; y <= r; ++y)
                for (int z = -r; z <= r; ++z) {
                    double d2 = double(x * x + y * y + z * z) / double(r * r);
                    if (d2 < 1.0) g.setVoxel({cx + x, cy + y, cz + z}, float(1.0 - d2));
                }
        placed += ball;  // overlaps make the true fill a little lower; the active count is reported
    }
    g.write(path);
}

int scaling(const BenchArgs& b)
{
    struct Point { std::string curve; double x; double seconds; std::string note; };
    std::vector<Point> pts;
    auto timed = [&](const std::string& input, std::vector<std::string> extra, const std::string& res) {
        std::string path = b.out + "/scaling.exr";
        double s = renderTimed(input, b.pass, extra, res, path);
        std::remove(path.c_str());
        return s;
    };
    for (const char* res : {"160x90", "320x180", "640x360", "1280x720"}) {
        int w = 0, h = 0;
        std::sscanf(res, "%dx%d", &w, &h);
        pts.push_back({"image size", double(w) * h, timed(b.input, {}, res), std::string(res) + " pixels"});
        progress(b, std::string("image ") + res + ": " + g3(pts.back().seconds) + " s");
    }
    for (double fill : {0.001, 0.01, 0.1, 0.5}) {
        std::string path = b.out + "/blobs-fill" + g3(fill) + ".vdb";
        writeBlobs(path, 256, fill);
        pts.push_back({"occupancy", fill, timed(path, {"--sigma-a", "20"}, b.res), "256^3 region, fill " + g3(fill)});
        progress(b, "fill " + g3(fill) + ": " + g3(pts.back().seconds) + " s");
        std::remove(path.c_str());
    }
    for (int n : {64, 128, 256, 512}) {
        std::string path = b.out + "/blobs-n" + std::to_string(n) + ".vdb";
        writeBlobs(path, n, 0.05);
        pts.push_back({"grid size", double(n), timed(path, {"--sigma-a", "20"}, b.res), std::to_string(n) + "^3, fill 0.05"});
        progress(b, "grid " + std::to_string(n) + ": " + g3(pts.back().seconds) + " s");
        std::remove(path.c_str());
    }
    unsigned cores = std::max(1u, std::thread::hardware_concurrency());
    for (unsigned t : {1u, 2u}) {
        if (t > cores) continue;
        pts.push_back({"threads", double(t), timed(b.input, {"--threads", std::to_string(t)}, b.res), std::to_string(t) + " threads"});
        progress(b, std::to_string(t) + " threads: " + g3(pts.back().seconds) + " s");
    }
    std::ostringstream csv, md;
    csv << "curve,x,seconds,note\n";
    md << "# Scaling: " << b.input << "\n\nRender seconds (exact integrator, as brume reports them). Image-size and thread rows "
       << "render the input; occupancy and grid-size rows render generated sparse blobs (sigma_a 20) at " << b.res << ".\n\n"
       << "| curve | x | seconds | case |\n|---|---|---|---|\n";
    std::map<std::string, PlotSeries> curves;
    for (const Point& p : pts) {
        csv << p.curve << "," << p.x << "," << p.seconds << ",\"" << p.note << "\"\n";
        md << "| " << p.curve << " | " << g3(p.x) << " | " << g3(p.seconds) << " | " << p.note << " |\n";
        curves[p.curve].name = p.curve;
        curves[p.curve].points.push_back({p.x, p.seconds});
    }
    const std::map<std::string, std::string> xLabel{{"image size", "pixels"}, {"occupancy", "fill ratio"},
                                                    {"grid size", "grid edge (voxels)"}, {"threads", "threads"}};
    for (auto& [name, s] : curves) {
        std::string file = name;
        std::replace(file.begin(), file.end(), ' ', '-');
        writeText(b.out + "/scaling-" + file + ".svg", logLogSvg({"Time against " + name, xLabel.at(name), "render seconds", 0, ""}, {s}));
    }
    writeText(b.out + "/scaling.csv", csv.str());
    writeText(b.out + "/scaling.md", md.str());
    if (!b.quiet) std::fputs(md.str().c_str(), stdout);
    return 0;
}

} // namespace

int benchCommand(const std::vector<std::string>& args)
{
    BenchArgs b;
    if (!parseBenchArgs(args, b)) return 0;
    makeFolder(b.out);
    return b.scaling ? scaling(b) : frontier(b);
}

} // namespace brume
