// libFuzzer target for brume's .vdb loading path: the check in a child process (the ordinary brume binary
// named by BRUME_CHECKER, since OpenVDB 10 itself crashes on some inputs), then what `brume render`'s
// reading child does after it (the framing checks, the read and the build of the flat tree), here in
// process under AddressSanitizer. A finding is an input that passes the check and then misbehaves in the
// reading child's code, or an error that escapes as something other than brume::Error.
#include "brume/core/error.h"
#include "brume/volume/volume.h"
#include "handoff.h"
#include "isolate.h"

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <unistd.h>

namespace {

std::string gDir, gPath, gChecker;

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
    gChecker = checker;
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
        brume::runIsolated(gChecker, {"__check-vdb", gPath}, gPath);
        brume::Volume v = brume::loadVolumeHere(gPath, "", {}, brume::TreeBuffer::onHeap);
        (void)v;
    } catch (const brume::Error&) {
        // the expected outcome for a bad file: a one-line error
    }
    return 0;
}
