// How an input file is read: render, info and convert share these (see docs/convert.md).
#pragma once
#include <string>

namespace brume {

struct InputOptions {
    std::string from;  // the format where the extension does not say: vdb, nvdb, nifti, nrrd, mrc, raw, mesh
    // raw arrays
    int dims[3] = {0, 0, 0};
    std::string type;  // u8 i8 u16 i16 u32 i32 u64 i64 f32 f64
    bool bigEndian = false;
    double voxelSize = 0;  // raw (0: 1), meshes (0: from their bounds), point grids (0: their own)
    unsigned long long headerBytes = 0;  // raw: bytes to skip before the array
    double spacing[3] = {0, 0, 0};       // raw: voxel size per axis (0: voxelSize)
    bool hasOrigin = false;
    double origin[3] = {0, 0, 0};        // raw: the first voxel's centre
    // DICOM
    std::string series;  // the SeriesInstanceUID to read where a folder holds several
    // meshes
    double halfWidth = 3;     // narrow band half width, in voxels
    bool fog = false;         // a fog volume instead of a level set
    bool checkVolume = true;  // a closed mesh's conversion must enclose the mesh's volume
    // .vdb point grids without 'pscale' / 'density' attributes
    double pointRadius = 0;   // each point a sphere of this world radius (0: the voxel that holds it)
    double pointDensity = 1;  // each point's density
    // dense volumes
    bool keepNaN = false;  // keep NaN and infinite values (default: refuse the file)
    // Values below 0 (CT in Hounsfield units: a dense scan's minimum, or a grid's background below 0, is its
    // empty value): stored less that value so that it is empty space and the rest keeps its differences
    // (Volume::valueOffset). Set by the commands that read values as values (transfer functions,
    // isosurfaces, slices), not by density rendering, where values below 0 are 0.
    bool keepNegative = false;
};

} // namespace brume
