#include "frontier.h"
#include "brume/core/error.h"

#include <nlohmann/json.hpp>

#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sys/wait.h>
#include <unistd.h>

namespace brume {
namespace {

using json = nlohmann::json;


} // namespace

std::string selfExe()
{
    char buf[PATH_MAX];
    ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
    if (n <= 0) throw IoError("cannot find the brume program (/proc/self/exe)");
    return std::string(buf, size_t(n));
}

int runProgram(const std::vector<std::string>& argv, std::string& log)
{
    int fds[2];
    if (pipe(fds) != 0) throw IoError(std::string("cannot run ") + argv[0] + ": " + std::strerror(errno));
    pid_t pid = fork();
    if (pid < 0) throw IoError(std::string("cannot run ") + argv[0] + ": " + std::strerror(errno));
    if (pid == 0) {
        dup2(fds[1], STDOUT_FILENO);
        dup2(fds[1], STDERR_FILENO);
        close(fds[0]);
        close(fds[1]);
        std::vector<char*> a;
        for (const std::string& s : argv) a.push_back(const_cast<char*>(s.c_str()));
        a.push_back(nullptr);
        execvp(a[0], a.data());
        std::fprintf(stderr, "cannot run %s: %s\n", a[0], std::strerror(errno));
        _exit(127);
    }
    close(fds[1]);
    log.clear();
    char buf[4096];
    ssize_t n;
    while ((n = read(fds[0], buf, sizeof buf)) > 0) log.append(buf, size_t(n));
    close(fds[0]);
    int status = 0;
    waitpid(pid, &status, 0);
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

double renderTimed(const std::string& input, const std::vector<std::string>& passThrough,
                   const std::vector<std::string>& args, const std::string& res, const std::string& path,
                   double* fixedSeconds)
{
    const std::string statsPath = path + ".stats.json";
    std::vector<std::string> argv{selfExe(), "render", input, "-o", path, "--res", res, "--quiet", "--stats-json", statsPath};
    argv.insert(argv.end(), passThrough.begin(), passThrough.end());
    argv.insert(argv.end(), args.begin(), args.end());
    std::string log;
    const int status = runProgram(argv, log);
    json stats;
    if (status == 0) {
        std::ifstream in(statsPath);
        stats = json::parse(in, nullptr, /*allow_exceptions=*/false);
    }
    std::remove(statsPath.c_str());
    if (status != 0 || !stats.is_object() || !stats.contains("stats")) {
        std::string line = log.substr(0, log.find('\n'));
        throw IoError("render with" + [&] { std::string s; for (auto& a : args) s += " " + a; return s; }() +
                      " failed: " + (line.empty() ? "status " + std::to_string(status) : line));
    }
    const double seconds = stats["stats"].value("seconds", 0.0);
    if (fixedSeconds) *fixedSeconds = std::min(seconds, stats["stats"].value("cache_seconds", 0.0));
    return seconds;
}

SceneProbe probeScene(const std::string& input, const std::vector<std::string>& passThrough, const std::string& res,
                      const std::string& dir)
{
    // The same resolution as the renders: the automatic framing depends on the aspect ratio.
    std::vector<std::string> argv{selfExe(), "render", input, "-o", dir + "/probe.exr", "--res", res, "--dry-run", "--json", "--quiet"};
    argv.insert(argv.end(), passThrough.begin(), passThrough.end());
    std::string log;
    if (runProgram(argv, log) != 0) {
        std::string line = log.substr(0, log.find('\n'));
        throw IoError(line.rfind("brume: ", 0) == 0 ? line.substr(7) : line);
    }
    const json j = json::parse(log, nullptr, /*allow_exceptions=*/false);
    if (!j.is_object() || !j.contains("plan") || !j.contains("camera"))
        throw IoError(input + ": brume render --dry-run --json printed no plan");
    SceneProbe p;
    p.scattering = j["plan"].value("scattering", false);
    p.multiple = j["plan"].value("multiple_scattering", false);
    p.emission = j["plan"].value("emission", false);
    p.layers = j["plan"].value("layers", 0);
    const json& c = j["camera"];
    p.cameraType = c.value("type", "persp");
    for (int k = 0; k < 3; ++k) {
        p.eye[k] = c["eye"][k].get<double>();
        p.lookAt[k] = c["look_at"][k].get<double>();
        p.up[k] = c["up"][k].get<double>();
    }
    p.fov = c.value("fov", 40.0);
    p.volumes = j.value("volumes", 0);
    if (j.contains("volume")) {
        p.volumeFile = j["volume"].value("file", "");
        p.grid = j["volume"].value("grid", "");
        p.voxelSize = j["volume"]["voxel_size"][0].get<double>();
        const json& m = j["medium"];
        p.sigmaA = m["sigma_a"][0].get<double>();
        p.greySigma = m["sigma_a"][0] == m["sigma_a"][1] && m["sigma_a"][1] == m["sigma_a"][2];
        p.densityScale = m.value("density_scale", 1.0);
        p.g = m.value("g", 0.0);
    }
    return p;
}

Reference renderReference(const std::string& input, const std::vector<std::string>& passThrough, const SceneProbe& p,
                          int maxSpp, const std::string& res, const std::string& dir)
{
    Reference r;
    if (!p.multiple) {
        r.seconds = renderTimed(input, passThrough,
                                {"--integrator", "exact", "--filter", "trilinear", "--threshold", "0", "--no-shadow-cache",
                                 "--shadow-step", "0"},
                                res, dir + "/reference.exr");
        r.image = readExr(dir + "/reference.exr");
        r.how = std::string("exact trilinear integration") + (p.scattering ? " with exact shadow rays" : "") +
                " and no early termination: the closed form in double stored as float";
        return r;
    }
    std::string half = std::to_string(2 * maxSpp);
    // Exact shadow rays for next-event estimation, whatever the scene asks for: the cache's bias is the
    // settings' error, not the reference's.
    const std::vector<std::string> exact{"--threshold", "0", "--no-shadow-cache", "--shadow-step", "0"};
    auto half_ = [&](const char* seed) {
        std::vector<std::string> a{"--spp", half, "--seed", seed};
        a.insert(a.end(), exact.begin(), exact.end());
        return a;
    };
    r.seconds = renderTimed(input, passThrough, half_("101"), res, dir + "/reference_a.exr") +
                renderTimed(input, passThrough, half_("202"), res, dir + "/reference_b.exr");
    Image a = readExr(dir + "/reference_a.exr"), b = readExr(dir + "/reference_b.exr");
    r.selfError = 0.5 * compareImages(a, b).rmse;
    r.image = a;
    for (size_t i = 0; i < a.rgba.size(); ++i) r.image.rgba[i] = 0.5f * (a.rgba[i] + b.rgba[i]);
    r.how = "random walks at " + std::to_string(4 * maxSpp) +
            " spp with exact shadow rays: two independent halves (seeds 101 and 202) averaged";
    return r;
}

} // namespace brume
