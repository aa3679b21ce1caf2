#include "isolate.h"
#include "brume/core/error.h"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <dirent.h>
#include <fcntl.h>
#include <fstream>
#include <poll.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

namespace brume {
namespace {

// How fast an honest read goes, at the slowest: OpenVDB's reader spends its time per node, and a float leaf
// can take as little as 129 bytes of the file (its value mask in the topology, again with its buffer, and a
// flag byte). Leaves of one active voxel each, 141 bytes a leaf, read at 7.4 MB/s on 2 busy cores (a 72 MB
// file of 512000 leaves in 9.7 s; the 744 MB cloud sample reads at 73 MB/s): 2 MB/s leaves a margin of 3.7
// for a slower machine.
constexpr double kSlowestHonestBytesPerSecond = 2e6;

// Watches a child read a regular file. OpenVDB's reader looping on a corrupt count burns CPU time without
// reading a byte (the stream it reads from has failed), while an honest read moves through the file every
// few milliseconds: sampled every 50 ms, never more than 0.1 s of CPU time between moves on the 744 MB cloud
// sample, the 1.1 GB uncompressed one, 72 MB of one-voxel leaves and 3M points, the sampling's own grain. So
// a child that uses kStuckCpuSeconds with the file open and none of its descriptors on it moved is stuck,
// whatever it does once it has closed the file (render's child builds the flat tree after reading). CPU time,
// not wall time: a read waiting on a slow disk, or a child waiting for a busy machine, uses none. Linux's
// /proc says where the child's descriptors stand; where it cannot, the watch sees nothing and the time limit
// remains.
constexpr double kStuckCpuSeconds = 0.5;

class ReadWatch {
public:
    ReadWatch(pid_t pid, const struct stat& file) : mPid(pid), mDev(file.st_dev), mIno(file.st_ino)
    {
        mOn = S_ISREG(file.st_mode) && clock_getcpuclockid(pid, &mClock) == 0;
    }

    // Samples the child; true once it is stuck.
    bool stuck()
    {
        if (!mOn) return false;
        timespec t{};
        if (clock_gettime(mClock, &t) != 0) return false;  // exited
        const double cpu = double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
        std::vector<long long> now = positions();
        if (now.empty() || now != mLast) {
            mLast = std::move(now);
            mCpuAtMove = cpu;
            return false;
        }
        return cpu - mCpuAtMove >= kStuckCpuSeconds;
    }

private:
    // The offsets of the child's descriptors open on the file, sorted; empty when none is.
    std::vector<long long> positions() const
    {
        std::vector<long long> out;
        const std::string proc = "/proc/" + std::to_string(mPid);
        DIR* dir = opendir((proc + "/fd").c_str());
        if (!dir) return out;
        while (const dirent* e = readdir(dir)) {
            struct stat st{};
            if (e->d_name[0] == '.' || stat((proc + "/fd/" + e->d_name).c_str(), &st) != 0 || st.st_dev != mDev ||
                st.st_ino != mIno)
                continue;
            std::ifstream info(proc + "/fdinfo/" + e->d_name);
            std::string key;
            long long pos = -1;
            while (info >> key)
                if (key == "pos:" && (info >> pos)) break;
            out.push_back(pos);
        }
        closedir(dir);
        std::sort(out.begin(), out.end());
        return out;
    }

    pid_t mPid;
    dev_t mDev;
    ino_t mIno;
    bool mOn = false;
    clockid_t mClock{};
    std::vector<long long> mLast;
    double mCpuAtMove = -1;
};

std::string tenths(double seconds)
{
    char b[32];
    std::snprintf(b, sizeof b, "%.1f", seconds);
    return b;
}

// Starting the child and the checks after the read fit in 2 s. A child that builds from what it read
// (`__load-vdb`: the flat tree, points rasterised at a voxel size the user chose) does work the file's size
// does not bound, so it keeps 30 s.
double timeLimit(const std::vector<std::string>& args, double fileSize)
{
    const bool readOnly = !args.empty() && args[0] == "__check-vdb";
    return (readOnly ? 2.0 : 30.0) + fileSize / kSlowestHonestBytesPerSecond;
}

} // namespace

void runIsolated(const std::string& exe, const std::vector<std::string>& args, const std::string& path)
{
    struct stat st{};
    double size = stat(path.c_str(), &st) == 0 ? double(st.st_size) : 0.0;
    double physical = double(sysconf(_SC_PHYS_PAGES)) * double(sysconf(_SC_PAGE_SIZE));
    rlim_t memory = rlim_t(std::min(std::max(4.0 * 1024 * 1024 * 1024, 16.0 * size), 0.5 * physical));
    const double seconds = timeLimit(args, size);

    // argv before fork: the child of a threaded process must not allocate.
    std::vector<char*> argv{const_cast<char*>(exe.c_str())};
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    int fds[2];
    if (pipe(fds) != 0) throw IoError(path + ": cannot check the file: " + std::strerror(errno));
    pid_t pid = fork();
    if (pid < 0) {
        close(fds[0]);
        close(fds[1]);
        throw IoError(path + ": cannot check the file: " + std::strerror(errno));
    }
    if (pid == 0) {
        // Child: limits, stderr into the pipe, then exec (nothing of the parent's threads or heap survives).
        struct rlimit as{memory, memory};
        setrlimit(RLIMIT_AS, &as);
        struct rlimit core{0, 0};
        setrlimit(RLIMIT_CORE, &core);
        dup2(fds[1], STDERR_FILENO);
        int devnull = open("/dev/null", O_WRONLY);
        if (devnull >= 0) dup2(devnull, STDOUT_FILENO);
        close(fds[0]);
        close(fds[1]);
        // Descriptors the parent made without close-on-exec (the handoff's memfd) stay open across exec.
        execv(exe.c_str(), argv.data());
        _exit(127);
    }
    close(fds[1]);
    fcntl(fds[0], F_SETFL, O_NONBLOCK);
    std::string message;
    auto nextSample = std::chrono::steady_clock::now();
    const auto deadline = nextSample + std::chrono::duration<double>(seconds);
    ReadWatch watch(pid, st);
    int status = 0;
    bool done = false, timedOut = false, stuck = false;
    while (!done) {
        char buf[512];
        ssize_t n;
        while ((n = read(fds[0], buf, sizeof buf)) > 0)
            if (message.size() < 4096) message.append(buf, size_t(n));
        pid_t r = waitpid(pid, &status, WNOHANG);
        if (r == pid) { done = true; break; }
        const auto now = std::chrono::steady_clock::now();
        if (now >= nextSample) {
            nextSample = now + std::chrono::milliseconds(50);
            stuck = watch.stuck();
        }
        if (stuck || now > deadline) {
            kill(pid, SIGKILL);
            waitpid(pid, &status, 0);
            timedOut = !stuck;
            break;
        }
        struct pollfd p{fds[0], POLLIN, 0};
        poll(&p, 1, 20);
    }
    char buf[512];
    ssize_t n;
    while ((n = read(fds[0], buf, sizeof buf)) > 0)
        if (message.size() < 4096) message.append(buf, size_t(n));
    close(fds[0]);
    // Keep the message's last line that says something (OpenVDB may print warnings first).
    std::string line;
    size_t start = 0;
    while (start < message.size()) {
        size_t end = message.find('\n', start);
        std::string l = message.substr(start, end == std::string::npos ? std::string::npos : end - start);
        if (!l.empty()) line = l;
        if (end == std::string::npos) break;
        start = end + 1;
    }
    if (stuck)
        throw IoError(path + ": corrupt file: OpenVDB's reader went round in a loop (" + tenths(kStuckCpuSeconds) +
                      " s of CPU time without reading a byte of the file)");
    if (timedOut) throw IoError(path + ": reading it did not finish in " + tenths(seconds) + " s (corrupt file?)");
    if (WIFSIGNALED(status)) {
        int sig = WTERMSIG(status);
        if (sig == SIGKILL || sig == SIGSEGV || sig == SIGABRT || sig == SIGBUS)
            throw IoError(path + ": corrupt file: reading it crashed OpenVDB (" + strsignal(sig) +
                          (line.empty() ? "" : "; " + line) + ")");
        throw IoError(path + ": reading it was stopped by signal " + std::to_string(sig));
    }
    if (WIFEXITED(status) && WEXITSTATUS(status) == 127 && line.empty())
        throw IoError(path + ": cannot check the file: cannot run " + exe);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        if (line.find("bad_alloc") != std::string::npos || line.find("out of memory") != std::string::npos)
            throw IoError(path + ": corrupt file: reading it needs more memory than the file can justify");
        // The child's message already names the file.
        throw IoError(line.empty() ? path + ": cannot read as a .vdb file" : line);
    }
    // What the child warned about while reading (already formatted as brume's warning lines).
    if (!message.empty()) std::fputs(message.c_str(), stderr);
}

} // namespace brume
