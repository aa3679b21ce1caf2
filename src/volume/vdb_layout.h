// Private to src/volume: checks of a .vdb file's framing that OpenVDB 10 does not make.
#pragma once
#include <string>

namespace brume {

// Reads the header, the file metadata and each grid's descriptor, metadata and transform name straight
// from the bytes, checking every size and offset against the file's length: the grid positions must be in
// order and inside the file, and every string and metadata record inside its grid. OpenVDB reads past such
// errors (a file cut by one byte loads with a wrong last voxel; an offset past the end is ignored; a
// metadata size of 2^31 silently drops the rest of the metadata). Throws IoError naming the file and the
// first problem. Files older than format 222, or written without grid offsets, are only checked up to
// their header.
void checkVdbLayout(const std::string& path);

} // namespace brume
