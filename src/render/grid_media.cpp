// Media read from a further grid of a volume's file: emission and blackbody temperature. Each kind is a
// provider here and one line of gridMediumKinds(); its knobs (the grid's name, its scales) are in
// src/scene/knob_table.cpp, and loadScene and addVolume (src/render/plan.cpp) take every kind listed.
#include "brume/render/medium.h"
#include "describe.h"
#include "brume/render/blackbody.h"

#include <cstdio>

namespace brume {
namespace {

// The emitting grids: light without extinction, so their values never bound a free path.
class EmitterMedium : public Medium {
public:
    glm::dvec3 extinction(double) const override { return glm::dvec3(0.0); }
    glm::dvec3 scattering(double, const glm::dvec3&, Filter, WalkCounters&) const override { return glm::dvec3(0.0); }
    glm::dvec3 maxExtinction(double, double) const override { return glm::dvec3(0.0); }
    glm::dvec3 depth(const std::function<double(double)>&, double, double) const override { return glm::dvec3(0.0); }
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
    // A temperature of 0 or less is no fire, whatever the offset (the value of empty space).
    glm::dvec3 emission(double v) const override { return v > 0.0 ? mColour * blackbodyRgbFast(v * mScale + mOffset) : glm::dvec3(0.0); }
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

glm::dvec3 emissionColour(const MediumDesc& md)
{
    return positive(md.emission) ? md.emission : glm::dvec3(1.0);
}

} // namespace

std::shared_ptr<const Medium> emissionGridMedium(double scale, const glm::dvec3& colour)
{
    return std::make_shared<EmissionGridMedium>(scale, colour);
}

std::shared_ptr<const Medium> blackbodyMedium(double scale, double offset, const glm::dvec3& colour)
{
    return std::make_shared<BlackbodyMedium>(scale, offset, colour);
}

const std::vector<GridMediumKind>& gridMediumKinds()
{
    static const std::vector<GridMediumKind> kinds = {
        {"emission", &MediumDesc::emissionGrid,
         [](const MediumDesc& md) { return emissionGridMedium(md.emissionScale, emissionColour(md)); }},
        {"temperature", &MediumDesc::temperatureGrid,
         [](const MediumDesc& md) { return blackbodyMedium(md.temperatureScale, md.temperatureOffset, emissionColour(md) * md.emissionScale); }},
    };
    return kinds;
}

} // namespace brume
