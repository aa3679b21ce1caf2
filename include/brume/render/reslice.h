// Slices (multi-planar reformatting): the field resampled on a plane with the renderer's reconstruction
// (nearest or trilinear), pixel centres on a regular grid, as a radiologist's viewer shows a scan.
#pragma once
#include "brume/core/filter.h"

#include <glm/glm.hpp>

#include <vector>

namespace brume {

struct Volume;

// Pixel (i, j), (0, 0) top-left, has its centre at centre + ((i + 0.5) - width / 2) pixel u
// + (height / 2 - (j + 0.5)) pixel v: u to the right, v up, both unit and orthogonal.
struct SliceView {
    glm::dvec3 centre{0.0}, u{1, 0, 0}, v{0, 1, 0};
    double pixel = 1.0;  // world units
    int width = 1, height = 1;
};

// The plane through `point` with unit normal n and image axes u, v (v along `up` made orthogonal to n,
// u = v x n), framed on the volume's box (voxel extents) as projected onto the plane, centred on the
// point's projection of the box's centre: pixel size `pixel` (0: the smallest voxel side) and the image
// the size that covers it, or, with width and height given, the pixel that fits it into them. Throws
// ValueError for a zero normal or an up along the normal.
SliceView planeView(const Volume& vol, const glm::dvec3& point, const glm::dvec3& n, const glm::dvec3& up, double pixel,
                    int width = 0, int height = 0);
// Axis-aligned planes at world coordinate `at` along axis 0, 1 or 2, framed as 3D Slicer's slice views of a
// world in RAS (+x the patient's right, +y anterior, +z superior; brume's medical readers map their patient
// frames to it), radiological: x (sagittal): u = -y, v = +z; y (coronal): u = -x, v = +z; z (axial): u = -x,
// v = +y.
SliceView axisView(const Volume& vol, int axis, double at, double pixel, int width = 0, int height = 0);

// The field at every pixel centre (0 outside the data), row-major from the top-left.
std::vector<float> resample(const Volume& vol, Filter filter, const SliceView& view);

} // namespace brume
