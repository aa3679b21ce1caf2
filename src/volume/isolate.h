// Private to src/volume: reading an untrusted file in a child process.
#pragma once
#include <string>

namespace brume {

// Runs `exe __check-vdb path` in a child with a memory limit (max(4 GiB, 16 x the file's size), at most
// half of physical memory) and a time limit (30 s plus 1 s per 10 MB). Throws IoError naming the file with
// the child's message, or saying that reading it crashed, hung or ran out of memory.
void checkInChildProcess(const std::string& exe, const std::string& path);

} // namespace brume
