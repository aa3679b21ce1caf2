// Shading for direct volume rendering (Real-Time Volume Graphics, ch. 5): the gradient of the reconstructed
// field as the normal, Blinn-Phong with the scene's lights (or a headlight, a light at the camera), two
// sided, blended in by the gradient's magnitude so that homogeneous regions, whose gradient is noise, keep
// their unshaded colour. It changes the emitted associated colour of the transfer-function layers it is
// on for:  E' = (1 - w) E + w (E (ka + kd sum_l |N.L_l| R_l) + kappa ks sum_l |N.H_l|^n R_l),
// w = min(1, |grad f| / g0), N = grad f / |grad f|, H_l the half vector of L_l and the view direction.
#pragma once
#include "brume/core/filter.h"
#include "brume/render/light.h"

#include <glm/glm.hpp>

#include <vector>

namespace brume {

class DensityTree;
struct Volume;

struct DvrShading {
    bool on = false;
    double ambient = 0.2, diffuse = 0.8, specular = 0.3, shininess = 24.0;
    double gradientScale = 1.0;  // g0: the gradient magnitude (value per world unit) shaded fully
    bool smoothNormals = true;   // trilinear: interpolated central differences; false: the exact gradient
    std::vector<Light> lights;   // empty: a headlight of radiance 1 along each camera ray
};

// The gradient, in index units, of the field at cell-space point q (integrator.h's densityAtCell):
// trilinear: the exact derivative of the interpolant in the cell holding q; nearest: central differences of
// the voxels around the one holding q (the constant field has no gradient of its own).
glm::dvec3 gradientAtCell(const DensityTree& tree, Filter filter, const glm::dvec3& q);
// Smooth normals (trilinear only): central differences at the cell's eight voxels, interpolated trilinearly
// (continuous across cell faces, as VTK's shading is; the exact gradient jumps there and shows the voxels).
glm::dvec3 smoothGradientAtCell(const DensityTree& tree, const glm::dvec3& q);
// The gradient in world units at world point x: smooth or exact (trilinear); nearest is central differences.
glm::dvec3 worldGradient(const Volume& vol, Filter filter, const glm::dvec3& x, bool smooth);

// E' above for emission E and extinction kappa at x, gradient g (world units), camera ray direction d.
glm::dvec3 shadeEmission(const DvrShading& s, const glm::dvec3& E, double kappa, const glm::dvec3& g, const glm::dvec3& x,
                         const glm::dvec3& d);

// A surface of colour C with unit normal n at x: C (ka + kd sum |N.L| R) + ks sum |N.H|^n R.
glm::dvec3 shadeSurface(const DvrShading& s, const glm::dvec3& C, const glm::dvec3& n, const glm::dvec3& x, const glm::dvec3& d);

} // namespace brume
