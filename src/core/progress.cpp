#include "brume/core/progress.h"
#include "brume/core/error.h"

#include <cstdio>
#include <unistd.h>

namespace brume {

void checkFailed(const char* expr, const char* file, int line, const std::string& values)
{
    throw Error(std::string("internal check failed: ") + expr + " (" + values + ") at " + file + ":" +
                std::to_string(line));
}

bool stderrIsTerminal() { return isatty(STDERR_FILENO) == 1; }

Progress::Progress(std::string label, long total, bool enabled)
    : mLabel(std::move(label)), mTotal(total > 0 ? total : 1), mEnabled(enabled && stderrIsTerminal())
{
}

Progress::~Progress() { finish(); }

void Progress::advance(long n)
{
    long done = mDone.fetch_add(n) + n;
    if (mEnabled) draw(done);
}

void Progress::draw(long done)
{
    int percent = int(100.0 * double(done) / double(mTotal));
    std::lock_guard<std::mutex> lock(mMutex);
    if (percent == mLastPercent || mFinished) return;
    mLastPercent = percent;
    const int width = 40;
    int filled = percent * width / 100;
    std::fprintf(stderr, "\r%s [%s%s] %3d%%", mLabel.c_str(), std::string(filled, '#').c_str(),
                 std::string(width - filled, ' ').c_str(), percent);
    std::fflush(stderr);
}

void Progress::finish()
{
    std::lock_guard<std::mutex> lock(mMutex);
    if (mEnabled && !mFinished && mLastPercent >= 0) {
        std::fprintf(stderr, "\r%s\r", std::string(mLabel.size() + 50, ' ').c_str());
        std::fflush(stderr);
    }
    mFinished = true;
}

} // namespace brume
