// brume merge: the parts of a frame (render --tile) into one EXR.
#include "brume/core/error.h"
#include "brume/io/image.h"
#include "cli.h"
#include "commands.h"
#include "brume/scene/frames.h"

#include <cstdio>

namespace brume {

namespace {
const char* kMergeAbout =
    "The parts of a frame that brume render --tile I/N wrote (EXR data windows of one display window) into one\n"
    "EXR: pixels copied as they are (equal bit for bit to the frame rendered whole), the parts' counters and\n"
    "times summed in the header. With --frame F, a run of # or $F in PARTS and OUT is that frame.\n";
} // namespace

int mergeCommand(const std::vector<std::string>& args)
{
    std::vector<std::string> inputs;
    std::string out;
    int frame = -1;
    bool quiet = false;
    CLI::App app(kMergeAbout, "brume merge");
    setUpCommand(app);
    app.add_option("PARTS", inputs, "the parts, .exr")->type_name("")->required();
    app.add_option("-o,--output", out, "the frame to write, .exr")->type_name("OUT")->required();
    app.add_option("--frame", frame, "put frame F into the parts' and OUT's # or $F")->type_name("F")->check(CLI::NonNegativeNumber);
    app.add_flag("-q,--quiet", quiet, "no summary line");
    if (!parseCommand(app, "merge", args)) return 0;
    if (frame >= 0) {
        for (std::string& p : inputs)
            if (hasFramePattern(p)) p = frameFile(p, frame);
        out = frameFile(out, frame);
    }
    if (out.size() < 4 || out.compare(out.size() - 4, 4, ".exr") != 0) throw UsageError("merge: the output must be .exr");
    checkWritable(out);
    std::vector<Image> parts;
    for (const std::string& p : inputs) parts.push_back(readExr(p));
    Image merged;
    try {
        merged = mergeParts(parts, inputs);
    } catch (const ValueError& e) {
        throw IoError(e.what());  // the files do not fit together: a run-time failure, not a usage error
    }
    writeImage(out, merged);
    if (!quiet) std::fprintf(stderr, "brume: merged %zu parts into %dx%d -> %s\n", parts.size(), merged.width, merged.height, out.c_str());
    return 0;
}

} // namespace brume
