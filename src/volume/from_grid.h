// Private to src/volume: from an OpenVDB float grid to brume's Volume.
#pragma once
#include "brume/volume/volume.h"
#include "vdb_log.h"

#include <openvdb/openvdb.h>

namespace brume {


// Copies the grid's tree into a flat tree in the buffer `allocate` gives, replacing NaN, infinite and
// negative values by zero (counted in the report), and takes its transform. A level set is first turned
// into a fog volume. A grid whose background is below 0 is a signed field whose background is its empty
// value: with `keepNegative` (InputOptions) stored less that value (Volume::valueOffset), else read as a
// density (negative values 0). The grid is spent: its leaf values are released as they are copied. Throws
// IoError naming `file` for transforms and backgrounds brume cannot use.
Volume volumeFromGrid(openvdb::FloatGrid& grid, const std::string& file, bool keepNegative = false,
                      const TreeBuilder::Allocate& allocate = TreeBuffer::onHeap);

} // namespace brume
