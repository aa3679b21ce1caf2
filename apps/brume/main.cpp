// brume: a renderer for sparse volumes in OpenVDB files. One try/catch maps errors to exit statuses:
// 0 success, 1 a run-time failure (bad file, I/O), 2 a usage error.
#include "brume/core/error.h"
#include "brume/volume/volume.h"
#include "commands.h"

#include <cstdio>
#include <exception>
#include <new>

namespace {

const char* kHelp =
    "brume " BRUME_VERSION " - a renderer for sparse volumes in OpenVDB (.vdb) files\n"
    "\n"
    "Usage:\n"
    "  brume render FILE.vdb|SCENE.json -o OUT.exr|OUT.png [options]\n"
    "  brume info FILE.vdb\n"
    "  brume bench FILE.vdb|SCENE.json [--out DIR] [--peer] [--scaling] [render options]\n"
    "  brume convert IN OUT.vdb|OUT.nvdb [options] [operations]\n"
    "  brume slice FILE -o OUT.png|OUT.exr [--axis x|y|z --at W | --plane P,N | --ortho3] [options]\n"
    "  brume merge PARTS.exr... -o OUT.exr [--frame F]\n"
    "  brume farm submit SCENE --frames A-B [--tiles N] [--partition P] [--dry-run] -o OUT | status DIR | resubmit DIR\n"
    "  brume --help | --version\n"
    "\n"
    "Commands:\n"
    "  render   render a .vdb file (its first float grid, framed automatically) or a scene file\n"
    "  info     list the grids of a .vdb file\n"
    "  bench    measure error against time for every quality setting (or --scaling)\n"
    "  convert  NIfTI, NRRD, MRC/CCP4, raw arrays, meshes, .vdb, .nvdb in; sparse .vdb or .nvdb out\n"
    "  slice    the field on a plane (multi-planar reformatting): windowed PNG or raw-value EXR\n"
    "  merge    the parts of a frame (render --tile I/N) into one EXR, bit for bit the whole frame\n"
    "  farm     render a sequence on Slurm: frames x tiles as a job array, then a merge job\n"
    "\n"
    "Run 'brume COMMAND --help' for a command's options. Exit status: 0 success, 1 run-time failure,\n"
    "2 usage error.\n";

} // namespace

int main(int argc, char** argv)
{
    std::vector<std::string> args(argv + 1, argv + argc);
    try {
        if (args.empty()) throw brume::UsageError("missing command (try 'brume --help')");
        const std::string cmd = args[0];
        std::vector<std::string> rest(args.begin() + 1, args.end());
        if (cmd == "--help" || cmd == "-h" || cmd == "help") {
            std::fputs(kHelp, stdout);
            return 0;
        }
        if (cmd == "--version") {
            std::puts("brume " BRUME_VERSION);
            return 0;
        }
        if (cmd == "__check-vdb" && rest.size() == 1) return brume::checkFileMain(rest[0]);
        if (cmd == "__load-vdb") return brume::loadFileMain(rest);
        // Files are untrusted: read each one in a child process first (see volume.h).
        brume::setIsolatedLoading("/proc/self/exe");
        if (cmd == "render") return brume::renderCommand(rest);
        if (cmd == "info") return brume::infoCommand(rest);
        if (cmd == "bench") return brume::benchCommand(rest);
        if (cmd == "convert") return brume::convertCommand(rest);
        if (cmd == "slice") return brume::sliceCommand(rest);
        if (cmd == "merge") return brume::mergeCommand(rest);
        if (cmd == "farm") return brume::farmCommand(rest);
        throw brume::UsageError("unknown command '" + cmd + "' (try 'brume --help')");
    } catch (const brume::UsageError& e) {
        std::fprintf(stderr, "brume: %s\n", e.what());
        return 2;
    } catch (const brume::Error& e) {
        std::fprintf(stderr, "brume: %s\n", e.what());
        return 1;
    } catch (const std::bad_alloc&) {
        std::fprintf(stderr, "brume: out of memory\n");
        return 1;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "brume: %s\n", e.what());
        return 1;
    }
}
