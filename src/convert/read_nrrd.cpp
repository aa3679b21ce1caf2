// NRRD through teem's nrrd library (Debian: libteem-dev), the format's reference implementation: attached
// and detached (.nhdr) headers, raw, gzip and other encodings, space directions and origin.
#include "brume/core/error.h"
#include "dense.h"

#include <teem/biff.h>
#include <teem/nrrd.h>

#include <cmath>
#include <cstdio>
#include <vector>
#include <cstdlib>
#include <memory>
#include <sys/stat.h>

namespace brume {
namespace {

std::string biffMessage()
{
    char* err = biffGetDone(NRRD);
    std::string s = err ? err : "unknown error";
    std::free(err);
    for (char& c : s)
        if (c == '\n') c = ' ';
    while (!s.empty() && s.back() == ' ') s.pop_back();
    // teem's messages nest "[nrrd] nrrdLoad: ..." lines; the last says what is wrong.
    size_t at = s.rfind("[nrrd] ");
    return at == std::string::npos ? s : s.substr(at + 7);
}

// A data file pattern must hold exactly one integer conversion (%d or %i with flags and a width); any
// other conversion would make the formatting read arguments that are not there.
bool onePatternNumber(const char* f)
{
    int numbers = 0;
    for (const char* p = f; *p; ++p) {
        if (*p != '%') continue;
        if (p[1] == '%') { ++p; continue; }
        ++p;
        while (*p == '0' || *p == '-' || *p == '+' || *p == ' ' || *p == '#') ++p;
        while (*p >= '0' && *p <= '9') ++p;
        if (*p != 'd' && *p != 'i') return false;
        ++numbers;
    }
    return numbers == 1;
}

// Every data file a detached header names, header-relative names resolved: "data file: NAME", a
// printf-style pattern with a range ("data file: slice.%03d 1 93 1", teem keeps it as dataFNFormat), or
// "data file: LIST" followed by one name per line (teem's dataFN array). Empty for attached data.
std::vector<std::string> dataFiles(const NrrdIoState& nio, const std::string& path)
{
    std::vector<std::string> names;
    if (nio.dataFNFormat) {
        if (!onePatternNumber(nio.dataFNFormat))
            throw IoError(path + ": the data file pattern '" + std::string(nio.dataFNFormat) +
                          "' must hold one %d (with an optional width) and no other conversion");
        const int step = nio.dataFNStep;
        if (step == 0) return names;
        for (int i = nio.dataFNMin; step > 0 ? i <= nio.dataFNMax : i >= nio.dataFNMax; i += step) {
            char buf[4096];
            std::snprintf(buf, sizeof buf, nio.dataFNFormat, i);
            names.push_back(buf);
            if (names.size() > (1u << 24)) break;  // far more files than any volume has
        }
    } else {
        const unsigned n = nio.dataFNArr ? nio.dataFNArr->len : 0;
        for (unsigned i = 0; i < n; ++i) names.push_back(nio.dataFN[i] ? nio.dataFN[i] : "");
    }
    for (std::string& fn : names)
        if (!fn.empty() && fn[0] != '/' && nio.path && *nio.path) fn = std::string(nio.path) + "/" + fn;
    return names;
}

} // namespace

DenseGrid readNrrd(const std::string& path)
{
    struct stat st{};
    if (stat(path.c_str(), &st) != 0) throw IoError(path + ": no such file");
    // The header alone first: teem allocates what the header declares before reading, so a header that
    // declares more than its data could hold (a raw file shorter than it, a gzip stream that cannot
    // inflate that far) is refused here, before gigabytes are allocated.
    {
        std::unique_ptr<Nrrd, Nrrd* (*)(Nrrd*)> hdr(nrrdNew(), nrrdNuke);
        std::unique_ptr<NrrdIoState, NrrdIoState* (*)(NrrdIoState*)> nio(nrrdIoStateNew(), nrrdIoStateNix);
        nio->skipData = 1;
        if (nrrdLoad(hdr.get(), path.c_str(), nio.get())) throw IoError(path + ": cannot read as NRRD: " + biffMessage());
        double declared = double(nrrdElementNumber(hdr.get())) * double(nrrdElementSize(hdr.get()));
        double available = 0;
        bool known = true;  // a data file that cannot be found is left to nrrdLoad to report
        std::vector<std::string> files = dataFiles(*nio, path);
        for (const std::string& fn : files) {
            struct stat ds{};
            if (stat(fn.c_str(), &ds) == 0) available += double(ds.st_size);
            else known = false;
        }
        if (files.empty()) available = double(st.st_size);  // attached data
        const std::string enc = nio->encoding ? nio->encoding->name : "raw";
        // Deflate and bzip2 inflate at most about 1032:1 and 45899:1 (their formats' limits); text at
        // least one byte per value.
        double most = enc == "raw" ? available : enc == "gzip" ? 1100.0 * available : enc == "bzip2" ? 46000.0 * available
                                                                                    : 8.0 * available;
        if (known && declared > most)
            throw IoError(path + ": the header declares " + std::to_string(size_t(declared)) + " bytes of " + enc +
                          " data, more than its " + std::to_string(size_t(available)) + " bytes of data can hold (truncated?)");
    }
    std::unique_ptr<Nrrd, Nrrd* (*)(Nrrd*)> nin(nrrdNew(), nrrdNuke);
    if (nrrdLoad(nin.get(), path.c_str(), nullptr)) throw IoError(path + ": cannot read as NRRD: " + biffMessage());
    Nrrd* n = nin.get();
    if (n->dim != 3)
        throw IoError(path + ": holds " + std::to_string(n->dim) + "-D data; brume converts 3-D volumes");
    if (n->type == nrrdTypeBlock || n->type == nrrdTypeUnknown) throw IoError(path + ": NRRD type block is not a scalar");
    std::unique_ptr<Nrrd, Nrrd* (*)(Nrrd*)> nf(nrrdNew(), nrrdNuke);
    if (nrrdConvert(nf.get(), n, nrrdTypeFloat)) throw IoError(path + ": cannot convert to float: " + biffMessage());
    DenseGrid g;
    for (int k = 0; k < 3; ++k) g.n[k] = int64_t(n->axis[k].size);
    size_t count = size_t(g.n[0] * g.n[1] * g.n[2]);
    const float* data = static_cast<const float*>(nf->data);
    g.values.assign(data, data + count);
    // Sample (i, j, k) lies at origin + i d0 + j d1 + k d2 in the file's space (the NRRD spec's "space
    // directions"), or, where a space is named without directions, at i s0, j s1, k s2 along the space's
    // axes from its per-axis spacings (as teem and VTK read them), or from the spacings where it names no
    // space.
    auto spacing = [&](int k) { return std::isfinite(n->axis[k].spacing) && n->axis[k].spacing != 0 ? n->axis[k].spacing : 1.0; };
    if (n->spaceDim == 3) {
        bool directions = true;
        for (int k = 0; k < 3; ++k) directions = directions && std::isfinite(n->axis[k].spaceDirection[0]);
        for (int k = 0; k < 3; ++k) {
            if (!directions) {
                if (!std::isfinite(n->axis[k].spacing))
                    throw IoError(path + ": axis " + std::to_string(k) + " has neither a space direction nor a spacing");
                g.worldFromIndex[k][k] = spacing(k);
                continue;
            }
            if (!std::isfinite(n->axis[k].spaceDirection[0]))
                throw IoError(path + ": axis " + std::to_string(k) + " has no space direction");
            for (int r = 0; r < 3; ++r) g.worldFromIndex[k][r] = n->axis[k].spaceDirection[r];
        }
        for (int r = 0; r < 3; ++r) g.worldFromIndex[3][r] = std::isfinite(n->spaceOrigin[r]) ? n->spaceOrigin[r] : 0.0;
        // A patient space other than RAS is flipped to it (dense.h); teem counts scanner-xyz as LPS.
        const int sp = n->space;
        if (sp == nrrdSpaceLeftPosteriorSuperior || sp == nrrdSpaceScannerXYZ) {
            const bool flip[3] = {true, true, false};
            toRas(g, flip, sp == nrrdSpaceScannerXYZ ? "scanner-xyz (LPS)" : "left-posterior-superior space");
        } else if (sp == nrrdSpaceLeftAnteriorSuperior) {
            const bool flip[3] = {true, false, false};
            toRas(g, flip, "left-anterior-superior space");
        }
    } else if (n->spaceDim == 0) {
        for (int k = 0; k < 3; ++k) g.worldFromIndex[k][k] = spacing(k);
    } else {
        throw IoError(path + ": a " + std::to_string(n->spaceDim) + "-D space; brume places volumes in 3-D space");
    }
    countNonFinite(g);
    return g;
}

} // namespace brume
