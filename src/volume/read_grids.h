// Private to brume's libraries: every grid of a .vdb file, read the safe way (the framing checks, the
// check in a child process where the program enabled it, then an eager read, then the checks against the
// file's own metadata; see docs/robustness.md), and the grid to read as density. Throw IoError naming the
// file.
#pragma once
#include "brume/volume/volume.h"

#include <openvdb/openvdb.h>

#include <string>
#include <vector>

namespace brume {

openvdb::GridPtrVecPtr readGridsChecked(const std::string& path);

// "#I" names the I-th grid of a file (0 first, as brume info numbers them): true and `index` set.
bool gridIndex(const std::string& name, size_t& index);

// The grid `name` names ("#I", or a name: the first of that name); throws IoError listing the file's grids
// when none. Where other grids share its name, a note says how to reach them.
openvdb::GridBase::Ptr findGrid(const openvdb::GridPtrVec& grids, const std::string& name, const std::string& path,
                                std::vector<std::string>* notes = nullptr);

// The grid `name` names (findGrid), or (empty name) the first float grid, else the first other scalar grid
// (double, int32, int64, bool), else the first point data grid.
openvdb::GridBase::Ptr chooseDensityGrid(const openvdb::GridPtrVec& grids, const std::string& name, const std::string& path,
                                         std::vector<std::string>* notes = nullptr);

// The grid as float density: float grids as they are; double, int32, int64 and bool values converted;
// point data grids rasterised (OpenVDB's FrustumRasterizer: radius from 'pscale' or o.pointRadius,
// density from 'density' or o.pointDensity, at o.voxelSize or the point grid's own). What was done is added
// to `notes`.
openvdb::FloatGrid::Ptr asDensityGrid(const openvdb::GridBase::Ptr& g, const std::string& path, const InputOptions& o,
                                      std::vector<std::string>& notes);

struct PointGridInfo {
    bool isPoints = false;
    unsigned long long count = 0;
    std::vector<std::string> attributes;  // "name (type)"
};
PointGridInfo describePoints(const openvdb::GridBase::Ptr& g);

} // namespace brume
