// Private to src/volume: reading an untrusted file in a child process.
#pragma once
#include <string>
#include <vector>

namespace brume {

// Runs `exe args...` in a child with a memory limit (max(4 GiB, 16 x the size of `path`), at most half of
// physical memory) and a time limit (30 s plus 1 s per 10 MB). Descriptors without close-on-exec stay open in it.
// On success the child's stderr (warnings) is copied to ours; otherwise throws IoError naming `path` with
// the child's last line, or saying that reading it crashed, hung or ran out of memory.
void runIsolated(const std::string& exe, const std::vector<std::string>& args, const std::string& path);

} // namespace brume
