// A transfer function: colour and opacity over the scalar value, piecewise linear between control points
// and constant beyond the first and the last (Real-Time Volume Graphics, ch. 4).
//
// Opacity is read one of two ways:
//  - extinction (default): `opacity` is the extinction per world unit, kappa(v), linear between points,
//    so along a trilinear cell, where the value is a cubic in t, kappa is a cubic between the parameters
//    where the value crosses a control value: optical depth integrates exactly piece by piece;
//  - per distance d0 (VTK's ScalarOpacityUnitDistance): `opacity` a in [0, 1] is the opacity of a slab of
//    thickness d0, so kappa(v) = -ln(1 - a(v)) / d0 with a linear between points, and a step of length d
//    has opacity 1 - (1 - a)^(d / d0) (VTK's correction, exact for constant a).
// The emitted colour is associated: radiance C(v) kappa(v) per world unit, so a thick region of constant
// value shows C.
#pragma once
#include <glm/glm.hpp>

#include <string>
#include <vector>

namespace brume {

struct TransferPoint {
    double value = 0.0;
    glm::dvec3 color{1.0};
    double opacity = 0.0;
};

struct TransferFunction {
    std::vector<TransferPoint> points;  // strictly increasing values, at least one
    double unitDistance = 0.0;          // 0: opacity is extinction per world unit; > 0: VTK's unit distance
    // A colormap's values are 0..1 across a range: the one given (rangeGiven), else the data's, set when
    // the plan is made (mapped()).
    bool relative = false;
    bool rangeGiven = false;
    double rangeLo = 0.0, rangeHi = 1.0;

    // The same function with relative values u placed at lo + u (hi - lo).
    TransferFunction mapped(double lo, double hi) const;

    glm::dvec3 color(double v) const;
    double opacity(double v) const;     // the control opacity, interpolated
    double extinction(double v) const;  // kappa(v), per world unit
    // The largest extinction over values in [lo, hi].
    double maxExtinction(double lo, double hi) const;
    // The values where the opacity (so kappa) has a kink: a ray is cut where its value crosses one.
    std::vector<double> knots() const;
    // "v:r,g,b,a;..." as the inline form writes it.
    std::string describe() const;
};

// VTK's gradient opacity: a factor in [0, 1] over the gradient's magnitude |grad f| (value per world unit),
// piecewise linear between points and constant beyond, that multiplies the extinction (and so the
// associated colour) of a transfer function at each sample; it hides homogeneous regions and keeps
// boundaries. (VTK multiplies the opacity per unit distance; the two agree where opacities are small.)
struct GradientOpacity {
    std::vector<std::pair<double, double>> points;  // (magnitude, factor), magnitudes strictly increasing
    double at(double g) const;
};
// "g:a;g:a;...", validated (magnitudes >= 0 and increasing, factors in [0, 1]); throws ValueError naming `what`.
GradientOpacity parseGradientOpacity(const std::string& text, const std::string& what);

// Checks a transfer function; throws ValueError naming `what` (an option or a file and key) for no points,
// values that are not strictly increasing, NaN or infinite numbers, negative colours or opacities, an
// opacity of 1 or more with a unit distance (it would be infinite extinction), or a bad unit distance.
void validateTransferFunction(const TransferFunction& tf, const std::string& what);

// 3D Slicer's presets (CT-AAA, CT-Bone, CT-Soft-Tissue, MR-Angio, MR-Default) from their published
// control points, opacity per 1 world unit as VTK's: true and `out` set where `name` is one.
bool transferPreset(const std::string& name, TransferFunction& out);
std::vector<std::string> transferPresetNames();

// Named colormaps (gray, and matplotlib's viridis, magma, inferno, plasma and cividis, all 256 entries),
// as relative transfer functions: the colour across the range, opacity (as extinction) rising linearly
// from 0 to 0.5 per world unit. True and `out` set where `name` is one.
bool transferColormap(const std::string& name, TransferFunction& out);
std::vector<std::string> transferColormapNames();

// The inline form "v:r,g,b,a;v:r,g,b,a;..." (a point may also be "v:a", white), or a preset's name,
// validated. Throws ValueError naming `what`.
TransferFunction parseTransferFunction(const std::string& text, const std::string& what);

// A JSON file {"unit_distance": d0 (optional), "points": [[v, r, g, b, a], ...]}, validated. Throws
// IoError naming the file and the key.
TransferFunction readTransferFunctionFile(const std::string& path);

} // namespace brume
