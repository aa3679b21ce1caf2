// What a file is, from its first bytes: so that a file given to the wrong reader gets a message naming
// what it is and what reads it, instead of "corrupt".
#pragma once
#include <string>

namespace brume {

struct FileKind {
    std::string format;  // a format brume reads: vdb, nvdb, nifti, nrrd, mrc, mesh; empty otherwise
    std::string what;    // a description for messages ("a NIfTI-1 volume", "a PNG image"); empty if unknown
};

// Looks at the first bytes of `path` (and its size); never throws (an unreadable file is unknown).
FileKind sniffFile(const std::string& path);

// "PATH: not a .vdb file: it is WHAT, which `brume info`/`render` read with --from FORMAT" and the like:
// one line for a file that a .vdb reader was given.
std::string notVdbMessage(const std::string& path);

} // namespace brume
