// How density is reconstructed between voxels; read by the traversal, the integrators and the scene.
#pragma once

namespace brume {

// Nearest: each voxel a constant cube. Trilinear: the dual cells between voxel centres, the product of
// linears (along a ray, a cubic in t).
enum class Filter { Nearest, Trilinear };

} // namespace brume
