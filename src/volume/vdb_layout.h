// Private to src/volume: checks of a .vdb file's framing that OpenVDB 10 does not make.
#pragma once
#include <string>

namespace brume {

// Reads the header, the file metadata and each grid's descriptor, metadata and transform name straight
// from the bytes, checking every size and offset against the file's length: the grid positions must be in
// order and inside the file, and every string and metadata record inside its grid. OpenVDB reads past such
// errors (a file cut by one byte loads with a wrong last voxel; an offset past the end is ignored; a
// metadata size of 2^31 silently drops the rest of the metadata). Then each grid's root tile and child
// counts against the bytes its topology has (OpenVDB loops over whatever count the file declares: a tile
// count of 2^30 spins for a minute). Throws IoError naming the file and the first problem. Files older than
// format 222 are only checked up to their header; of a stream (no grid offsets) only the first grid is checked.
void checkVdbLayout(const std::string& path);

} // namespace brume
