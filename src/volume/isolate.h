// Private to src/volume: reading an untrusted file in a child process.
#pragma once
#include <string>
#include <vector>

namespace brume {

// Runs `exe args...` in a child with a memory limit (max(4 GiB, 16 x the size of `path`), at most half of
// physical memory) and a time limit of 1 s per 2 MB of `path` (the slowest an honest read goes) plus 2 s
// for a child that only reads it (`__check-vdb`), or plus 30 s for one that also builds from it
// (`__load-vdb`); and stops it once it has used 0.5 s of CPU time with `path` open without moving through
// it (OpenVDB looping on a corrupt count). Descriptors without close-on-exec stay open in it.
// On success the child's stderr (warnings) is copied to ours; otherwise throws IoError naming `path` with
// the child's last line, or saying that reading it crashed, hung or ran out of memory.
void runIsolated(const std::string& exe, const std::vector<std::string>& args, const std::string& path);

} // namespace brume
