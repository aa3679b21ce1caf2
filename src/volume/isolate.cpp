#include "isolate.h"
#include "brume/core/error.h"

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <poll.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

namespace brume {

void runIsolated(const std::string& exe, const std::vector<std::string>& args, const std::string& path)
{
    struct stat st{};
    double size = stat(path.c_str(), &st) == 0 ? double(st.st_size) : 0.0;
    double physical = double(sysconf(_SC_PHYS_PAGES)) * double(sysconf(_SC_PAGE_SIZE));
    rlim_t memory = rlim_t(std::min(std::max(4.0 * 1024 * 1024 * 1024, 16.0 * size), 0.5 * physical));
    double seconds = 30.0 + size / 1e7;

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
    auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    int status = 0;
    bool done = false, timedOut = false;
    while (!done) {
        char buf[512];
        ssize_t n;
        while ((n = read(fds[0], buf, sizeof buf)) > 0)
            if (message.size() < 4096) message.append(buf, size_t(n));
        pid_t r = waitpid(pid, &status, WNOHANG);
        if (r == pid) { done = true; break; }
        if (std::chrono::steady_clock::now() > deadline) {
            kill(pid, SIGKILL);
            waitpid(pid, &status, 0);
            timedOut = true;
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
    if (timedOut)
        throw IoError(path + ": reading it did not finish in " + std::to_string(int(seconds)) + " s (corrupt file?)");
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
