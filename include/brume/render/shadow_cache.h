// A transmittance cache for one light (directional, or a point light): the density integral from every
// voxel centre of every leaf towards the light, computed once before the frame. Light reaching any point is
// then exp(-sigma_t * D) with D interpolated trilinearly between the eight surrounding voxel centres: an
// interpolation error instead of one exact shadow ray per point. Points outside leaves fall back to exact
// shadow rays. Storing the density integral, not the transmittance, keeps one cache for every colour
// channel and makes the interpolation exact wherever D is linear. With the nearest filter the density is
// constant inside a voxel, so D is instead taken from the point's own voxel centre and moved along the
// light through that voxel's density: exact for a light along an axis, and otherwise off by how D changes
// across the light over the point's offset from the centre (up to half a voxel of D's lateral slope), but
// free of the interpolation across a face towards empty space that the trilinear form has (directional
// lights; a point light's cache is trilinear with either filter).
//
// With a stride s > 1 the integrals are computed at every s-th voxel only (s^3 fewer shadow rays) and
// interpolated trilinearly between them with either filter: a coarser cache, cheaper to build, whose error
// grows with s (docs/accuracy.md).
//
// Two ways to build it (CacheBuild): an exact shadow ray from every lattice point (Rays: exact to float
// storage, one full walk per point), or a sweep through the leaves in light order (Sweep, the default):
// each point's integral is its upstream neighbours', interpolated bilinearly where its ray crosses the next
// lattice plane towards the light, plus the exact integral over the piece between. One short walk per point
// instead of a long one; exact for a light along a lattice axis, otherwise off by the bilinear
// interpolation of D across that plane, which accumulates along the light (docs/accuracy.md measures it).
// Points outside leaves that the stencil reads take exact rays.
#pragma once
#include "brume/render/integrator.h"
#include "brume/scene/scene.h"

#include <tbb/enumerable_thread_specific.h>

#include <vector>

namespace brume {

class ShadowCache {
public:
    // `ctx` gives the volume, filter, extinction and threshold; `light` is directional or a point (whose
    // cache is built by rays whatever `build` says: the sweep needs parallel light); `stride` is 1, 2, 4
    // or 8 voxels.
    ShadowCache(const RayContext& ctx, const Light& light, int stride, CacheBuild build, WalkCounters& counters);

    // D at index-space point p, or -1 where p's dual cell has no leaf.
    double densityIntegral(const glm::dvec3& indexPoint) const;
    // D at the eight corners of the dual cell whose lowest corner is voxel ijk (index dx*4 + dy*2 + dz), which
    // is trilinear inside it (the cell lies in one lattice cell): false where ijk is in no leaf, with the
    // nearest filter (whose D is not trilinear), or where a surface of ctx.occluders may block the light
    // of some point of ijk's leaf (a directional light's cache: the caller then asks point by point).
    bool dualCellCorners(const Coord& ijk, float out[8]) const;

private:
    template <class LatticeValue>
    void sweep(const RayContext& ctx, const glm::dvec3& toLight, tbb::enumerable_thread_specific<WalkCounters>& local,
               LatticeValue& latticeValue);

    const DensityTree* mTree;
    bool mNearest, mMoveAlongLight;  // the nearest filter's own lookup: directional, stride 1
    int mStride, mDim;  // lattice points every mStride voxels, mDim = 8 / mStride + 1 per leaf and axis
    glm::dvec3 mGradient;  // d(path length to the light) / d(index position) is -mGradient
    std::vector<float> mValues;  // mDim^3 per leaf, in the leaves' order, the far faces from the neighbours
    std::vector<unsigned char> mBlocked;  // per leaf: a surface may block the light (empty: no surfaces)
};

} // namespace brume
