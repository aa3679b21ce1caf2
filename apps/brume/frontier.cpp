#include "frontier.h"
#include "brume/core/error.h"

#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <sys/wait.h>
#include <unistd.h>

namespace brume {
namespace {

bool readTriple(std::istringstream& in, double* v)
{
    std::string t;
    in >> t;
    return std::sscanf(t.c_str(), "%lf,%lf,%lf", &v[0], &v[1], &v[2]) == 3;
}

// "step 0.5" labels without trailing zeros.
std::string num(double v)
{
    char b[32];
    std::snprintf(b, sizeof b, "%g", v);
    return b;
}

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
    std::vector<std::string> argv{selfExe(), "render", input, "-o", path, "--res", res};
    argv.insert(argv.end(), passThrough.begin(), passThrough.end());
    argv.insert(argv.end(), args.begin(), args.end());
    std::string log;
    int status = runProgram(argv, log);
    // The last line is the summary: "brume: WxH in S s (...)".
    size_t at = log.rfind(" in ");
    double seconds = -1;
    if (status == 0 && at != std::string::npos) seconds = std::atof(log.c_str() + at + 4);
    if (status != 0 || seconds < 0) {
        std::string line = log.substr(0, log.find('\n'));
        throw IoError("render with" + [&] { std::string s; for (auto& a : args) s += " " + a; return s; }() +
                      " failed: " + (line.empty() ? "status " + std::to_string(status) : line));
    }
    if (fixedSeconds) {
        // "... building the transmittance cache in S s)"
        size_t c = log.rfind("building the transmittance cache in ");
        *fixedSeconds = c == std::string::npos ? 0.0 : std::min(seconds, std::atof(log.c_str() + c + 36));
    }
    return seconds;
}

SceneProbe probeScene(const std::string& input, const std::vector<std::string>& passThrough, const std::string& res,
                      const std::string& dir)
{
    // The same resolution as the renders: the automatic framing depends on the aspect ratio.
    std::vector<std::string> argv{selfExe(), "render", input, "-o", dir + "/probe.exr", "--res", res, "--dry-run", "--quiet"};
    argv.insert(argv.end(), passThrough.begin(), passThrough.end());
    std::string log;
    if (runProgram(argv, log) != 0) {
        std::string line = log.substr(0, log.find('\n'));
        throw IoError(line.rfind("brume: ", 0) == 0 ? line.substr(7) : line);
    }
    SceneProbe p;
    std::istringstream lines(log);
    for (std::string line; std::getline(lines, line);) {
        if (line.rfind("plan: single scattering: on", 0) == 0) p.scattering = true;
        if (line.rfind("plan: multiple scattering: on", 0) == 0) p.multiple = true;
        if (line.rfind("plan: emission: on", 0) == 0) p.emission = true;
        std::istringstream in(line);
        std::string key, word;
        in >> key;
        if (key == "camera:") {
            in >> p.cameraType;
            while (in >> word) {
                if (word == "eye") readTriple(in, p.eye);
                else if (word == "look_at") readTriple(in, p.lookAt);
                else if (word == "up") readTriple(in, p.up);
                else if (word == "fov") in >> p.fov;
            }
        } else if (key == "volume:") {
            size_t q0 = line.find(" grid '"), q1 = line.find("' voxel size ");
            p.volumeFile = line.substr(8, q0 - 8);
            if (q0 != std::string::npos && q1 != std::string::npos) p.grid = line.substr(q0 + 7, q1 - q0 - 7);
            std::istringstream rest(line.substr(q1 + 13));
            double vs[3];
            readTriple(rest, vs);
            p.voxelSize = vs[0];
            rest >> word >> p.volumes;
        } else if (key == "medium:") {
            while (in >> word) {
                double v[3];
                if (word == "sigma_a" && readTriple(in, v)) {
                    p.sigmaA = v[0];
                    p.greySigma = v[0] == v[1] && v[1] == v[2];
                } else if (word == "density_scale") in >> p.densityScale;
                else if (word == "g") in >> p.g;
            }
        }
    }
    return p;
}

std::vector<Setting> frontierSettings(const SceneProbe& p, int maxSpp)
{
    std::vector<Setting> out;
    const double steps[] = {4, 2, 1, 0.5, 0.25, 0.125};
    if (p.multiple) {
        for (int spp = 1; spp <= maxSpp; spp *= 4)
            out.push_back({"random walk", std::to_string(spp) + " spp", double(spp), {"--spp", std::to_string(spp)}});
        return out;
    }
    if (p.scattering) {
        // Every knob explicit: a scene file may ask for the cache or marched shadows itself.
        for (double s : steps)
            out.push_back({"marched shadows", "shadow step " + num(s), 1 / s, {"--no-shadow-cache", "--shadow-step", num(s)}});
        for (int stride : {8, 4, 2})
            out.push_back({"transmittance cache", "cache stride " + std::to_string(stride), 1.0 / (stride * stride * stride),
                           {"--shadow-cache-stride", std::to_string(stride), "--shadow-step", "0"}});
        out.push_back({"transmittance cache", "cache", 1, {"--shadow-cache", "--shadow-cache-stride", "1", "--shadow-step", "0"}});
        out.push_back({"exact shadows", "exact", 1, {"--no-shadow-cache", "--shadow-step", "0"}});
        return out;
    }
    out.push_back({"exact nearest", "nearest", 1, {"--integrator", "exact", "--filter", "nearest"}});
    out.push_back({"exact trilinear", "trilinear", 1, {"--integrator", "exact", "--filter", "trilinear"}});
    for (double s : steps)
        out.push_back({"march trilinear", "step " + num(s), 1 / s, {"--integrator", "march", "--filter", "trilinear", "--step", num(s)}});
    return out;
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
