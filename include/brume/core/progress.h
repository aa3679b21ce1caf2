// A progress bar on stderr, drawn only when stderr is a terminal and the user did not ask for quiet.
#pragma once
#include <atomic>
#include <chrono>
#include <mutex>
#include <string>

namespace brume {

class Progress {
public:
    Progress(std::string label, long total, bool enabled);
    ~Progress();
    void advance(long n = 1);  // thread-safe
    void finish();

private:
    void draw(long done);
    std::string mLabel;
    long mTotal;
    bool mEnabled;
    std::atomic<long> mDone{0};
    std::mutex mMutex;
    int mLastPercent = -1;
    bool mFinished = false;
};

// True when stderr is an interactive terminal.
bool stderrIsTerminal();

} // namespace brume
