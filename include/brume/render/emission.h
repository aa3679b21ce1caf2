// Emission taken from a second grid (an emission grid, or a temperature grid through blackbody colour),
// which need not share the density grid's topology or transform. The camera ray's transmittance through
// the density is recorded once (OpticalDepthProfile); the emission grid is then walked with its own
// hierarchical DDA and its emission integrated by 2-point Gauss-Legendre over pieces of at most one of its
// cells, with the exact transmittance at each node: fourth order in the piece length.
#pragma once
#include "brume/render/integrator.h"

#include <vector>

namespace brume {

// The density integral along one ray as a function of t, exact: the segments of the density walk.
class OpticalDepthProfile {
public:
    void clear() { mSegs.clear(); }
    void addConstant(double t0, double t1, float v);
    void addCell(double t0, double t1, const Coord& ijk, const float* c, const CellRay& r);
    // Integral of the density from the ray's start to t (r: the density's cell-space ray).
    double to(double t, const CellRay& r) const;
    // The density at t (0 between segments).
    double density(double t, const CellRay& r) const;
    // Appends every segment's ends.
    void boundaries(std::vector<double>& out) const;

private:
    struct Seg {
        double t0, t1;
        double before, total;  // the integral up to t0, and over the segment
        bool constant;
        float v;
        Coord ijk;
        float c[8];
    };
    void add(const Seg& s);
    std::vector<Seg> mSegs;
};

// Records the density walk of the camera ray r (in the density's cell space) into `profile`, stopping where
// every channel's transmittance is below ctx.threshold.
void recordProfile(const RayContext& ctx, const CellRay& r, OpticalDepthProfile& profile, WalkCounters& counters);

struct EmissionGrid {
    const Volume* grid = nullptr;
    bool temperature = false;  // values are temperatures: emission = blackbody(value * scale + offset)
    double scale = 1.0, offset = 0.0;
    glm::dvec3 color{1.0};     // multiplies the emission (with temperature: the blackbody's brightness)
};

// Emitted radiance reaching the camera along o + t d, t in [0, tmax], from the emission grid, attenuated by
// the density whose integral along the same ray is `profile` (with extinction sigmaT).
glm::dvec3 gridEmission(const EmissionGrid& eg, Filter filter, const glm::dvec3& sigmaT, const OpticalDepthProfile& profile,
                        const CellRay& densityRay, const glm::dvec3& o, const glm::dvec3& d, double tmax,
                        WalkCounters& counters);

// Linear sRGB blackbody colour from a table (1 K steps to 50000 K), for per-sample use.
glm::dvec3 blackbodyRgbFast(double kelvin);

} // namespace brume
