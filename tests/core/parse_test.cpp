#include "brume/core/error.h"
#include "brume/core/parse.h"

#include <gtest/gtest.h>

using namespace brume;

TEST(Parse, ValuesAndErrors)
{
    EXPECT_EQ(parseVec3("1,-2.5,3e2", "--eye")[2], 300.0);
    EXPECT_EQ(parseColor("0.5", "--sigma-a")[1], 0.5);
    EXPECT_EQ(parseResolution("640x480", "--res")[1], 480);
    EXPECT_THROW(parseVec3("1,2", "--eye"), UsageError);
    EXPECT_THROW(parseNumber("nan", "--fov"), UsageError);
    EXPECT_THROW(parseNumber("1e999", "--fov"), UsageError);
    EXPECT_THROW(parseNumber("3x", "--fov"), UsageError);
    EXPECT_THROW(parseResolution("0x10", "--res"), UsageError);
    EXPECT_THROW(parseResolution("640", "--res"), UsageError);
    EXPECT_THROW(parseInteger("-1", "--threads", 1, 64), UsageError);
    try {
        parseVec3("a,b,c", "--eye");
        ADD_FAILURE() << "parseVec3 accepted 'a,b,c'";
    } catch (const UsageError& e) {
        EXPECT_NE(std::string(e.what()).find("--eye"), std::string::npos) << e.what();
    }
}
