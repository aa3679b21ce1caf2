// Private to brume's libraries: every grid of a .vdb file, read the safe way (the framing checks, the
// check in a child process where the program enabled it, then an eager read, then the checks against the
// file's own metadata; see docs/robustness.md). Throws IoError naming the file.
#pragma once
#include <openvdb/openvdb.h>

#include <string>

namespace brume {

openvdb::GridPtrVecPtr readGridsChecked(const std::string& path);

} // namespace brume
