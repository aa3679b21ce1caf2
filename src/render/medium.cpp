#include "brume/render/medium.h"
#include "describe.h"
#include "brume/render/blackbody.h"
#include "brume/render/integrator.h"

#include <cstdio>

namespace brume {
namespace {

class DensityMedium final : public Medium {
public:
    DensityMedium(const MediumCoeffs& m, const ColorGrid* color) : mM(m), mColor(color) {}
    glm::dvec3 extinction(double v) const override { return mM.sigmaT * v; }
    glm::dvec3 emission(double v) const override { return mM.emission * v; }
    glm::dvec3 scattering(double v, const glm::dvec3& x, Filter filter, WalkCounters& counters) const override
    {
        if (!mColor) return mM.sigmaS * v;
        ++counters.colorLookups;
        return mM.sigmaS * v * mColor->at(x, filter);
    }
    double g() const override { return mM.g; }
    glm::dvec3 maxExtinction(double, double hi) const override { return mM.sigmaT * hi; }
    bool proportional(MediumCoeffs& c) const override
    {
        c = mM;
        return true;
    }
    bool absorbs() const override { return positive(mM.sigmaT); }
    bool emits() const override { return positive(mM.emission); }
    bool scatters() const override { return positive(mM.sigmaS); }
    const ColorGrid* color() const override { return mColor; }
    std::string describe() const override
    {
        return "density (sigma_t " + rgb(mM.sigmaT) + ", sigma_s " + rgb(mM.sigmaS) + ", emission " + rgb(mM.emission) +
               " per unit density" + (mColor ? ", scattering coloured by a vec3 grid" : "") + ")";
    }

private:
    MediumCoeffs mM;
    const ColorGrid* mColor;
};

// The emitting grids: light without extinction, so their values never bound a free path.
class EmitterMedium : public Medium {
public:
    glm::dvec3 extinction(double) const override { return glm::dvec3(0.0); }
    glm::dvec3 scattering(double, const glm::dvec3&, Filter, WalkCounters&) const override { return glm::dvec3(0.0); }
    glm::dvec3 maxExtinction(double, double) const override { return glm::dvec3(0.0); }
    bool proportional(MediumCoeffs&) const override { return false; }
    bool absorbs() const override { return false; }
    bool emits() const override { return true; }
    bool scatters() const override { return false; }
};

class EmissionGridMedium final : public EmitterMedium {
public:
    EmissionGridMedium(double scale, const glm::dvec3& colour) : mE(colour * scale) {}
    glm::dvec3 emission(double v) const override { return mE * v; }
    std::string describe() const override { return "emission " + rgb(mE) + " per unit value"; }

private:
    glm::dvec3 mE;
};

class BlackbodyMedium final : public EmitterMedium {
public:
    BlackbodyMedium(double scale, double offset, const glm::dvec3& colour) : mScale(scale), mOffset(offset), mColour(colour) {}
    glm::dvec3 emission(double v) const override { return mColour * blackbodyRgbFast(v * mScale + mOffset); }
    std::string describe() const override
    {
        char buf[160];
        std::snprintf(buf, sizeof buf, "blackbody at value * %g + %g kelvin, times %s", mScale, mOffset, rgb(mColour).c_str());
        return buf;
    }

private:
    double mScale, mOffset;
    glm::dvec3 mColour;
};

} // namespace

glm::dvec3 ColorGrid::at(const glm::dvec3& world, Filter filter) const
{
    glm::dvec3 c;
    for (int k = 0; k < 3; ++k) {
        const Volume& v = *component[k];
        glm::dvec3 q = glm::dvec3(v.indexFromWorld * glm::dvec4(world, 1.0)) + (filter == Filter::Nearest ? 0.5 : 0.0);
        c[k] = densityAtCell(v.tree, filter, q);
    }
    return c;
}

std::shared_ptr<const Medium> densityMedium(const MediumCoeffs& m, const ColorGrid* color)
{
    return std::make_shared<DensityMedium>(m, color);
}

std::shared_ptr<const Medium> emissionGridMedium(double scale, const glm::dvec3& colour)
{
    return std::make_shared<EmissionGridMedium>(scale, colour);
}

std::shared_ptr<const Medium> blackbodyMedium(double scale, double offset, const glm::dvec3& colour)
{
    return std::make_shared<BlackbodyMedium>(scale, offset, colour);
}

} // namespace brume
