// Medium providers: what a grid's values mean optically. Every grid a ray walks is a layer (a volume and
// its provider): a density grid with its coefficients, an emission grid, a temperature grid glowing as a
// blackbody. The integrators ask the provider, never the grid, for extinction, scattering and emission
// at a value, and for bounds on extinction over a node's value range (majorants). Where extinction and
// emission are constants times the value, `proportional` says so and hands the constants over: the plan
// then picks the closed-form kernels (integrator.h).
#pragma once
#include "brume/core/filter.h"
#include "brume/scene/scene.h"
#include "brume/scene/transfer.h"

#include <glm/glm.hpp>

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace brume {

struct Volume;
struct WalkCounters;

// Coefficients per unit of the grid's value: already multiplied by the density scale.
struct MediumCoeffs {
    glm::dvec3 sigmaT{1.0};    // extinction, sigma_a + sigma_s
    glm::dvec3 sigmaS{0.0};    // scattering
    glm::dvec3 emission{0.0};
    double g = 0.0;            // Henyey-Greenstein asymmetry
};

// A colour field from a vec3 grid: one volume per component, sampled with the frame's filter.
struct ColorGrid {
    const Volume* component[3] = {nullptr, nullptr, nullptr};
    glm::dvec3 at(const glm::dvec3& world, Filter filter) const;
};

class Medium {
public:
    virtual ~Medium() = default;
    // Per world unit at grid value v (v >= 0: the tree holds no negative values).
    virtual glm::dvec3 extinction(double v) const = 0;
    virtual glm::dvec3 emission(double v) const = 0;
    // Scattering at value v and world point x (a colour grid is read there, counted in `counters`).
    virtual glm::dvec3 scattering(double v, const glm::dvec3& x, Filter filter, WalkCounters& counters) const = 0;
    virtual double g() const { return 0.0; }
    // The largest extinction, per channel, over values in [lo, hi]: the majorant of a node whose value range
    // (with the filter's halo) is [lo, hi].
    virtual glm::dvec3 maxExtinction(double lo, double hi) const = 0;
    // True when extinction and emission are c.sigmaT * v and c.emission * v (the closed forms hold); fills c.
    virtual bool proportional(MediumCoeffs& c) const = 0;
    virtual bool absorbs() const = 0;
    virtual bool emits() const = 0;
    virtual bool scatters() const = 0;
    // The colour grid that multiplies scattering, if any.
    virtual const ColorGrid* color() const { return nullptr; }
    // The transfer function behind a transferMedium (in the grid's stored values), else nullptr: what the
    // GPU raycaster uploads.
    virtual const TransferFunction* transfer() const { return nullptr; }
    // Values where extinction or emission have kinks (a transfer function's control values): the layered
    // integrator cuts the ray where the grid's value crosses one, so that each piece is smooth.
    virtual std::vector<double> knots() const { return {}; }
    // Optical depth over [a, b] for a provider that is not proportional, where value(t) is the grid's
    // value along the ray: one cubic crossing no knot on [a, b].
    virtual glm::dvec3 depth(const std::function<double(double)>& value, double a, double b) const = 0;
    // One phrase for --explain, e.g. "density (sigma_t 1,1,1, emission 0,0,0)".
    virtual std::string describe() const = 0;
};

// Extinction, scattering and emission proportional to density (m), scattering coloured by `color` if given.
std::shared_ptr<const Medium> densityMedium(const MediumCoeffs& m, const ColorGrid* color = nullptr);
// Emission colour * scale * value; no extinction.
std::shared_ptr<const Medium> emissionGridMedium(double scale, const glm::dvec3& colour);
// Emission blackbody(value * scale + offset) * colour (linear sRGB, brightness 1 at 6500 K); no extinction.
std::shared_ptr<const Medium> blackbodyMedium(double scale, double offset, const glm::dvec3& colour);

// A medium read from a further grid of a volume's .vdb file, named in its MediumDesc (an emission grid, a
// temperature grid). Each kind is a provider in src/render/grid_media.cpp and one line of gridMediumKinds();
// loadScene loads the grid of every kind a medium names and addVolume makes its layer.
struct GridMediumKind {
    const char* name;               // "emission", "temperature": the grid's role in messages and --explain
    std::string MediumDesc::*grid;  // the grid's name in the medium ("": none)
    std::shared_ptr<const Medium> (*make)(const MediumDesc& md);  // the provider for the medium's values
};
const std::vector<GridMediumKind>& gridMediumKinds();

// Extinction kappa(v) and associated colour C(v) kappa(v) from a transfer function (scene/transfer.h); no
// scattering. Optical depth is exact (Simpson on each cubic piece) when opacity is extinction, and to
// 1e-10 relative (adaptive Simpson) with a unit distance.
std::shared_ptr<const Medium> transferMedium(const TransferFunction& tf);

// One grid a ray walks and what its values mean.
struct VelocityGrid;

struct Layer {
    const Volume* vol = nullptr;
    std::shared_ptr<const Medium> medium;
    std::string name;  // for --explain: "density 'density'", "temperature grid 'temperature'"
    bool shaded = false;  // its emission is shaded by the plan's DVR shading (render/shading.h)
    std::shared_ptr<const GradientOpacity> gradientOpacity = nullptr;  // multiplies extinction and emission per sample
    std::shared_ptr<const std::vector<IsoSurface>> isosurfaces = nullptr;  // surfaces inside the layer (exact kernel)
    const VelocityGrid* velocity = nullptr;  // motion blur: the layer moves with it (render/motion.h)
};

} // namespace brume
