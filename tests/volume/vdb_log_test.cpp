// OpenVDB's own log lines reach the user as one brume line naming the file being read, without terminal
// colour codes, and not at all when warnings are off (--quiet).
#include "brume/volume/volume.h"
#include "vdb_log.h"

#include <gtest/gtest.h>
#include <log4cplus/logger.h>
#include <log4cplus/loggingmacros.h>

using namespace brume;

TEST(VdbLog, OpenVdbWarningsBecomeOneBrumeLine)
{
    initOpenVdb();
    log4cplus::Logger openvdb = log4cplus::Logger::getInstance(LOG4CPLUS_TEXT("openvdb"));
    const std::string file = "smoke.vdb";
    testing::internal::CaptureStderr();
    {
        ReadingFile reading(file);
        LOG4CPLUS_WARN(openvdb, "unsupported VDB file format (expected version 224 or earlier, got 225)\n");
    }
    LOG4CPLUS_INFO(openvdb, "an info line, below the warning level");
    std::string out = testing::internal::GetCapturedStderr();
    EXPECT_EQ(out, "brume: warning: smoke.vdb: unsupported VDB file format (expected version 224 or earlier, got 225) (OpenVDB)\n");
    EXPECT_EQ(out.find('\033'), std::string::npos);

    setLibraryWarnings(false);
    testing::internal::CaptureStderr();
    LOG4CPLUS_WARN(openvdb, "quiet");
    EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
    setLibraryWarnings(true);
}
