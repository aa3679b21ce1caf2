// brume convert: dense volumes (NIfTI, NRRD, MRC/CCP4, raw arrays) and triangle meshes in, sparse .vdb or
// NanoVDB .nvdb out, with operations applied in the order given. Only src/convert sees OpenVDB,
// nifticlib, teem and assimp.
#pragma once
#include "brume/volume/input.h"
#include "brume/volume/volume.h"

#include <string>
#include <vector>

namespace brume {

struct ConvertOp {
    enum class Kind { Threshold, Window, Clip, Resample, Prune, SetBackground, Stats } kind;
    double v[6] = {};  // threshold: v[0]; window: lo, hi; clip: x0..z1 (world); resample: voxel size; background: v[0]
};

struct ConvertOptions {
    std::string grid;    // .vdb/.nvdb input: the grid to convert (default: the first float grid)
    std::vector<std::string> moreInputs;  // DICOM: further files of the series, after the first
    InputOptions input;  // how the input is read
    std::vector<ConvertOp> ops;
    // output
    std::string compression = "blosc";  // .vdb: blosc zip none; .nvdb: blosc zip none
    bool half = false;
    std::string name;  // output grid name (default: density, or the input grid's)
    bool quiet = false;
};

// What was converted, for the summary line and --stats.
struct ConvertReport {
    std::string inputFormat;
    size_t inputVoxels = 0;       // dense voxels read (0 for meshes and .vdb)
    size_t triangles = 0;         // meshes
    size_t activeVoxels = 0, leaves = 0;
    double valueMin = 0, valueMax = 0;
    int bboxMin[3] = {}, bboxMax[3] = {};
    double worldMin[3] = {}, worldMax[3] = {};
    double voxelSize[3] = {};
    double meshVolume = 0, gridVolume = 0, volumeBound = 0;  // closed meshes: the enclosed volume check
    std::vector<std::string> notes;  // warnings (open mesh, ...) and --stats lines
};

// Reads `in`, applies the operations, writes `out` (whole or absent). Throws IoError naming the file and
// the problem, UsageError for options that do not fit the input.
ConvertReport convertFile(const std::string& in, const std::string& out, const ConvertOptions& opts);

// What a converter input holds, as lines for `brume info`: for dense formats the dimensions, the
// voxel-to-world matrix, the world box of the voxel centres, the value range and non-finite values; for
// meshes the vertices, triangles, bounds and open edges; for .nvdb the grid. Throws IoError as convertFile.
std::vector<std::string> describeInput(const std::string& path, const ConvertOptions& opts);

// A volume to render from any input convert reads, placed exactly as convert places it: .vdb files
// through loadVolume (and its child-process check), the rest read and converted in memory by the same
// readers with the same guards. What reading did is in the volume's notes.
Volume readVolume(const std::string& path, const std::string& gridName, const InputOptions& how);

// A triangle mesh for a scene (render's meshes): vertices and triangles as the converter reads them
// (assimp, welded by position, degenerate triangles dropped). Throws IoError naming the file.
void readTriangleMesh(const std::string& path, std::vector<glm::dvec3>& points, std::vector<glm::uvec3>& triangles);

// The input format, `from` when given, else a folder (DICOM), else by extension, else by content: "vdb",
// "nvdb", "nifti", "nrrd", "mrc", "dicom", "metaimage", "vtk", "vti", "cube", "raw", "mesh". Throws
// UsageError when none says.
std::string inputFormat(const std::string& path, const std::string& from);

} // namespace brume
