// libFuzzer target for brume's .vdb loading path, as `brume render` runs it: the path and framing checks,
// the check in a child process (the ordinary brume binary named by BRUME_CHECKER, since OpenVDB 10 itself
// crashes on some inputs), then the in-process read and the copy into brume's tree, here under
// AddressSanitizer. A finding is an input that passes the checks and then misbehaves in process, or an
// error that escapes as something other than brume::Error.
#include "brume/core/error.h"
#include "brume/volume/volume.h"

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <unistd.h>

namespace {

std::string gDir, gPath;

void cleanup()
{
    unlink(gPath.c_str());
    rmdir(gDir.c_str());
}

void setup()
{
    const char* checker = std::getenv("BRUME_CHECKER");
    if (!checker || !*checker) {
        std::fprintf(stderr, "fuzz_vdb: set BRUME_CHECKER to the brume program (the child-process check)\n");
        std::exit(2);
    }
    brume::setIsolatedLoading(checker);
    const char* tmp = std::getenv("TMPDIR");
    std::string tmpl = std::string(tmp && *tmp ? tmp : "/tmp") + "/brume-fuzz-XXXXXX";
    if (!mkdtemp(tmpl.data())) std::exit(2);
    gDir = tmpl;
    gPath = gDir + "/input.vdb";
    std::atexit(cleanup);
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    if (gDir.empty()) setup();
    FILE* f = std::fopen(gPath.c_str(), "wb");
    if (!f) return 0;
    std::fwrite(data, 1, size, f);
    std::fclose(f);
    try {
        brume::Volume v = brume::loadVolume(gPath, "");
        (void)v;
    } catch (const brume::Error&) {
        // the expected outcome for a bad file: a one-line error
    }
    return 0;
}
