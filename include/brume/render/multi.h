// Several volumes in one scene, overlapping or not, each with its own medium. Each volume's density along
// the camera ray is recorded with its own hierarchical DDA; the segments' ends of all volumes cut the ray
// into intervals inside which every volume's density is one cubic (or constant), integrated exactly:
// optical depth sum_v sigma_t,v I_v. Emission proportional to density adds E (1 - exp(-tau)) / tau with
// E = sum_v e_v I_v, exact where one volume is present or the volumes' e / sigma_t agree. Single scattering
// is integrated per interval piece of at most one cell as in the one-volume kernel (inscatter.h), with the
// mixture's albedo and the light's transmittance through every volume by exact shadow rays. Multiple scattering walks all volumes at once:
// the first collision is the nearest of each medium's own delta-tracked collision.
#pragma once
#include "brume/render/renderer.h"

#include <vector>

namespace brume {

struct VolumeLayer {
    const Volume* vol = nullptr;
    MediumDesc medium;
};

// Throws UsageError for what several volumes do not support yet (emission, temperature and colour grids;
// the march). The transmittance cache is not used with several volumes.
RenderPlan makeMultiPlan(const std::vector<VolumeLayer>& layers, const std::vector<LightDesc>& lights,
                         const IntegratorDesc& integ);

Image renderFrameMulti(const Camera& camera, const std::vector<VolumeLayer>& layers, const RenderPlan& plan,
                       const IntegratorDesc& integ, const FilmDesc& film, const RenderOptions& opts, RenderStats& stats);

} // namespace brume
