// OpenVDB's own log (log4cplus, logger "openvdb") printed its warnings raw, with terminal colour codes and
// no file name, even under --quiet. Its console appender is replaced by one that prints brume's one-line
// form, `brume: warning: FILE: message`, naming the file being read, and nothing when warnings are off.
#include "vdb_log.h"

#include <log4cplus/appender.h>
#include <log4cplus/logger.h>
#include <log4cplus/spi/loggingevent.h>
#include <openvdb/openvdb.h>

#include <atomic>
#include <cstdio>
#include <mutex>

namespace brume {
namespace {

std::atomic<bool> gShow{true};
thread_local const std::string* tFile = nullptr;

class BrumeAppender : public log4cplus::Appender {
public:
    BrumeAppender() { setName(LOG4CPLUS_TEXT("OPENVDB")); }  // the name OpenVDB looks for before adding its own
    ~BrumeAppender() override { destructorImpl(); }
    void close() override {}

protected:
    void append(const log4cplus::spi::InternalLoggingEvent& event) override
    {
        if (!gShow) return;
        std::string m = event.getMessage();
        for (char& c : m)
            if (c == '\n' || c == '\r') c = ' ';
        while (!m.empty() && m.back() == ' ') m.pop_back();
        const char* kind = event.getLogLevel() >= log4cplus::ERROR_LOG_LEVEL ? "error" : "warning";
        std::fprintf(stderr, "brume: %s: %s%s%s (OpenVDB)\n", kind, tFile ? tFile->c_str() : "", tFile ? ": " : "", m.c_str());
    }
};

} // namespace

void initOpenVdb()
{
    static std::once_flag once;
    std::call_once(once, [] {
        openvdb::initialize();  // installs OpenVDB's console appender, replaced here
        log4cplus::Logger logger = log4cplus::Logger::getInstance(LOG4CPLUS_TEXT("openvdb"));
        logger.removeAllAppenders();
        logger.addAppender(log4cplus::SharedAppenderPtr(new BrumeAppender));
        logger.setLogLevel(log4cplus::WARN_LOG_LEVEL);
    });
}

void setLibraryWarnings(bool show) { gShow = show; }
bool libraryWarnings() { return gShow; }

ReadingFile::ReadingFile(const std::string& path) : mPrevious(tFile) { tFile = &path; }
ReadingFile::~ReadingFile() { tFile = mPrevious; }

} // namespace brume
