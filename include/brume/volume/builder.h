// Builds a float grid in memory, for samples and tests: the same path from OpenVDB tree to Volume as a
// loaded file, without a file. Writes it to .vdb as well.
#pragma once
#include "brume/core/types.h"
#include "brume/volume/volume.h"

#include <array>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace brume {

class GridBuilder {
public:
    explicit GridBuilder(double voxelSize = 1.0);
    ~GridBuilder();
    GridBuilder(const GridBuilder&) = delete;
    GridBuilder& operator=(const GridBuilder&) = delete;

    // An affine worldFromIndex (column vectors, as GLM).
    void setTransform(const glm::dmat4& worldFromIndex);
    void setVoxel(const Coord& ijk, float value);
    // Fills the inclusive box [lo, hi] with an active constant; OpenVDB makes tiles where it can.
    void fillBox(const Coord& lo, const Coord& hi, float value);
    // An active tile at `level` (1: 8^3 voxels, 2: 128^3, 3: 4096^3) holding ijk.
    void setTile(int level, const Coord& ijk, float value);
    // Collapses constant nodes into tiles.
    void prune();
    // Replaces the grid by a narrow-band level set of a sphere (radius in world units) made by OpenVDB.
    void makeLevelSetSphere(double radius, double voxelSize);

    Volume build(const std::string& name = "density") const;
    void write(const std::string& path, const std::string& name = "density") const;
    // Several grids in one file, each with its name; `vectors`: vec3s grids, each from three builders' values
    // (x, y, z; the union of their active voxels, the first builder's transform).
    using Components = std::array<const GridBuilder*, 3>;
    static void writeGrids(const std::string& path, const std::vector<std::pair<std::string, const GridBuilder*>>& grids,
                           const std::vector<std::pair<std::string, Components>>& vectors = {});

private:
    struct Impl;
    std::unique_ptr<Impl> mImpl;
};

} // namespace brume
