#include "brume/render/reslice.h"
#include "brume/core/error.h"
#include "brume/render/integrator.h"
#include "brume/volume/volume.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace brume {
namespace {

// The box of the voxels' extents in world space: the 8 corners of [min - 0.5, max + 0.5] in index space.
void boxCorners(const Volume& vol, glm::dvec3 corners[8])
{
    const DensityTree& t = vol.tree;
    const glm::dvec3 a = t.hasDensity() ? glm::dvec3(t.densityMin.x, t.densityMin.y, t.densityMin.z) - 0.5 : glm::dvec3(-0.5);
    const glm::dvec3 b = t.hasDensity() ? glm::dvec3(t.densityMax.x, t.densityMax.y, t.densityMax.z) + 0.5 : glm::dvec3(0.5);
    for (int c = 0; c < 8; ++c)
        corners[c] = glm::dvec3(vol.worldFromIndex * glm::dvec4((c & 4) ? b.x : a.x, (c & 2) ? b.y : a.y, (c & 1) ? b.z : a.z, 1.0));
}

SliceView framed(const Volume& vol, const glm::dvec3& point, const glm::dvec3& n, const glm::dvec3& u, const glm::dvec3& v,
                 double pixel, int width, int height)
{
    glm::dvec3 corners[8];
    boxCorners(vol, corners);
    double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
    for (const glm::dvec3& c : corners) {
        const double p[2] = {glm::dot(c, u), glm::dot(c, v)};
        for (int k = 0; k < 2; ++k) {
            lo[k] = std::min(lo[k], p[k]);
            hi[k] = std::max(hi[k], p[k]);
        }
    }
    SliceView s;
    s.u = u;
    s.v = v;
    // In the plane, the box's projection is centred; along the normal, the plane stays through `point`.
    s.centre = 0.5 * (lo[0] + hi[0]) * u + 0.5 * (lo[1] + hi[1]) * v + glm::dot(point, n) * n;
    const double extent[2] = {hi[0] - lo[0], hi[1] - lo[1]};
    if (width > 0 && height > 0) {
        s.width = width;
        s.height = height;
        s.pixel = std::max(extent[0] / width, extent[1] / height);
        if (!(s.pixel > 0.0)) s.pixel = 1.0;
        return s;
    }
    s.pixel = pixel > 0.0 ? pixel : std::min(vol.voxelSize.x, std::min(vol.voxelSize.y, vol.voxelSize.z));
    // Rounded to the nearest whole pixel count (an extent of N voxels at the voxel size is N pixels).
    s.width = std::max(1, int(std::lround(extent[0] / s.pixel)));
    s.height = std::max(1, int(std::lround(extent[1] / s.pixel)));
    if (double(s.width) * s.height > 1e9) throw ValueError("slice: the image would have more than 1e9 pixels: give a larger --pixel-size");
    return s;
}

} // namespace

SliceView planeView(const Volume& vol, const glm::dvec3& point, const glm::dvec3& normal, const glm::dvec3& up, double pixel,
                    int width, int height)
{
    const double len = glm::length(normal);
    if (!(len > 0.0) || !std::isfinite(len)) throw ValueError("slice: the plane's normal must be a non-zero vector");
    const glm::dvec3 n = normal / len;
    glm::dvec3 v = up - glm::dot(up, n) * n;
    if (!(glm::length(v) > 1e-9 * glm::length(up))) throw ValueError("slice: --up must not be along the plane's normal");
    v = glm::normalize(v);
    const glm::dvec3 u = glm::cross(v, n);
    return framed(vol, point, n, u, v, pixel, width, height);
}

SliceView axisView(const Volume& vol, int axis, double at, double pixel, int width, int height)
{
    static const glm::dvec3 X(1, 0, 0), Y(0, 1, 0), Z(0, 0, 1);
    glm::dvec3 point(0.0);
    point[axis] = at;
    // World as RAS (the medical readers map their patient frames to it), shown as 3D Slicer's slice views:
    // radiological, the patient's left on the image's right.
    if (axis == 0) return framed(vol, point, X, -Y, Z, pixel, width, height);  // sagittal: anterior left
    if (axis == 1) return framed(vol, point, Y, -X, Z, pixel, width, height);  // coronal: seen from the front
    return framed(vol, point, Z, -X, Y, pixel, width, height);                 // axial: seen from the feet
}

std::vector<float> resample(const Volume& vol, Filter filter, const SliceView& s)
{
    std::vector<float> out(size_t(s.width) * size_t(s.height));
    tbb::parallel_for(0, s.height, [&](int j) {
        for (int i = 0; i < s.width; ++i) {
            const glm::dvec3 x = s.centre + ((i + 0.5) - 0.5 * s.width) * s.pixel * s.u + (0.5 * s.height - (j + 0.5)) * s.pixel * s.v;
            glm::dvec3 q(vol.indexFromWorld * glm::dvec4(x, 1.0));
            if (filter == Filter::Nearest) q += 0.5;
            out[size_t(j) * size_t(s.width) + size_t(i)] = float(densityAtCell(vol.tree, filter, q));
        }
    });
    return out;
}

} // namespace brume
