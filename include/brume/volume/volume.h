// A density volume ready to render: the flat tree, its transforms and what loading found.
#pragma once
#include "brume/volume/input.h"
#include "brume/volume/tree.h"

#include <glm/glm.hpp>

#include <string>
#include <vector>

namespace brume {

// Voxels that cannot be a density, replaced by zero when the tree was built.
struct SanitizeReport {
    size_t nan = 0, infinite = 0, negative = 0;
    size_t total() const { return nan + infinite + negative; }
};

struct Volume {
    std::string file;
    std::string gridName;
    DensityTree tree;
    glm::dmat4 worldFromIndex{1.0};  // affine; voxel i is centred on index point i
    glm::dmat4 indexFromWorld{1.0};
    glm::dvec3 voxelSize{1.0};       // lengths of the index axes in world units
    // A level set (signed distance, negative inside) is stored as (background - distance): 0 outside its
    // band, rising through the band to twice the background inside, an affine map that trilinear
    // interpolation commutes with, so that the value levelSetZero (the background, in world units) is
    // exactly its zero surface. 0: not a level set.
    double levelSetZero = 0.0;
    // A dense scan with values below 0 read with InputOptions::keepNegative: its true value is the stored
    // value plus this (the scan's minimum, stored as 0: empty space). 0: values are stored as they are.
    double valueOffset = 0.0;
    SanitizeReport sanitized;
    std::vector<std::string> notes;  // what reading did that a user should know: "note: FILE: ..." lines
    // Where the load's time went: reading the file (and converting its grid to float density), then
    // building the flat tree; `isolated` when both ran in a child process.
    struct LoadTimes {
        double read = 0.0, build = 0.0;
        bool isolated = false;
    } loadTimes;

    // World-space axis-aligned box around the voxels that carry density (voxel extents, plus the trilinear
    // filter's reach when `trilinear`); empty volumes give a unit box at the origin.
    void densityBoundsWorld(bool trilinear, glm::dvec3& lo, glm::dvec3& hi) const;
};

// Reads grid `gridName` of a .vdb file as density (when empty: the first float grid, else the first other
// scalar grid, else the first point grid, rasterised as `how` says), loading every leaf eagerly. Throws
// IoError naming the file for unreadable files, missing grids and grids that hold no scalar values.
Volume loadVolume(const std::string& path, const std::string& gridName, const InputOptions& how = {});

// The three components of the vec3 grid `gridName` as float volumes (active values and tiles), for colour;
// `signedParts`: six, the positive parts of x, y, z and then the negative parts negated (velocities).
// Throws IoError naming the file when the grid is missing or not a vec3 grid.
std::vector<Volume> loadVectorComponents(const std::string& path, const std::string& gridName, bool signedParts = false);

// From now on each .vdb is read in a child process with limits on time and memory, so that a file that
// crashes OpenVDB, hangs it or makes it allocate without bound fails with a clear error instead:
// loadVolume and loadVectorComponents read it there once (`exe __load-vdb ...`, which must call
// loadFileMain) and take the flat trees the child built in shared memory; inspectFile and the converter
// check it there (`exe __check-vdb FILE`, checkFileMain) and then read it themselves. Empty: read in process.
void setIsolatedLoading(const std::string& exe);
// The children's sides: read (and for __load-vdb hand over) the file; print the error and return 1, or
// return 0.
int checkFileMain(const std::string& path);
int loadFileMain(const std::vector<std::string>& args);

// Whether OpenVDB's own warnings are printed (as `brume: warning: FILE: ...`); off under --quiet.
void setLibraryWarnings(bool show);

// One line of `brume info`: a description of each grid in a .vdb file.
struct GridInfo {
    std::string name, type, gridClass;
    unsigned long long activeVoxels = 0;
    long long indexMin[3] = {0, 0, 0}, indexMax[3] = {0, 0, 0};
    bool emptyBounds = true;
    double worldMin[3] = {0, 0, 0}, worldMax[3] = {0, 0, 0};
    bool hasRange = false;
    double valueMin = 0, valueMax = 0;
    std::string rangeNote;  // e.g. "magnitude" for vector grids
    double voxelSize[3] = {0, 0, 0};
    unsigned long long leafCount = 0;
    unsigned long long memoryBytes = 0;
    bool hasBackground = false;  // scalar grids: the value outside the tree
    double background = 0;
    bool isPoints = false;  // an OpenVDB point data grid
    unsigned long long pointCount = 0;
    std::vector<std::string> pointAttributes;  // "name (type)"
};
std::vector<GridInfo> inspectFile(const std::string& path);

} // namespace brume
