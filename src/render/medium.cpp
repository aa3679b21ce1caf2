#include "brume/render/medium.h"
#include "describe.h"
#include "brume/render/integrator.h"

#include <cmath>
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
    glm::dvec3 depth(const std::function<double(double)>& value, double a, double b) const override
    {
        // Simpson: exact for the cubic a trilinear cell gives (the layered integrator takes the profile's
        // integral for proportional layers; this serves any caller that asks the provider).
        return mM.sigmaT * ((b - a) * (value(a) + 4.0 * value(0.5 * (a + b)) + value(b)) / 6.0);
    }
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

class TransferMedium final : public Medium {
public:
    explicit TransferMedium(const TransferFunction& tf) : mTf(tf), mKnots(tf.knots())
    {
        for (const TransferPoint& p : tf.points) {
            mAbsorbs = mAbsorbs || p.opacity > 0.0;
            mEmits = mEmits || (p.opacity > 0.0 && positive(p.color));
        }
    }
    glm::dvec3 extinction(double v) const override { return glm::dvec3(mTf.extinction(v)); }
    const TransferFunction* transfer() const override { return &mTf; }
    glm::dvec3 emission(double v) const override { return mTf.color(v) * mTf.extinction(v); }
    glm::dvec3 scattering(double, const glm::dvec3&, Filter, WalkCounters&) const override { return glm::dvec3(0.0); }
    glm::dvec3 maxExtinction(double lo, double hi) const override { return glm::dvec3(mTf.maxExtinction(lo, hi)); }
    bool proportional(MediumCoeffs&) const override { return false; }
    bool absorbs() const override { return mAbsorbs; }
    bool emits() const override { return mEmits; }
    bool scatters() const override { return false; }
    std::vector<double> knots() const override { return mKnots; }
    glm::dvec3 depth(const std::function<double(double)>& value, double a, double b) const override
    {
        auto k = [&](double t) { return mTf.extinction(value(t)); };
        const double m = 0.5 * (a + b), fa = k(a), fm = k(m), fb = k(b);
        // Opacity as extinction: kappa is linear in the value, the value a cubic in t, so kappa(t) is a
        // cubic and Simpson's rule is exact.
        if (mTf.unitDistance <= 0.0) return glm::dvec3((b - a) * (fa + 4.0 * fm + fb) / 6.0);
        return glm::dvec3(adaptiveSimpson(k, a, b, fa, fm, fb, (b - a) * (fa + 4.0 * fm + fb) / 6.0, 0));
    }
    std::string describe() const override
    {
        char unit[96];
        if (mTf.unitDistance > 0.0) std::snprintf(unit, sizeof unit, " (opacity per %g world units)", mTf.unitDistance);
        else std::snprintf(unit, sizeof unit, " (opacity as extinction per world unit)");
        return "transfer function " + mTf.describe() + unit;
    }

private:
    // Simpson with Richardson's estimate, halved until the estimate is below 1e-10 of the whole.
    template <class F>
    static double adaptiveSimpson(const F& f, double a, double b, double fa, double fm, double fb, double whole, int level)
    {
        const double m = 0.5 * (a + b), lm = 0.5 * (a + m), rm = 0.5 * (m + b);
        const double flm = f(lm), frm = f(rm);
        const double left = (m - a) * (fa + 4.0 * flm + fm) / 6.0, right = (b - m) * (fm + 4.0 * frm + fb) / 6.0;
        const double delta = left + right - whole;
        if (level >= 12 || std::abs(delta) <= 1.5e-9 * std::abs(left + right) + 1e-300)
            return left + right + delta / 15.0;
        return adaptiveSimpson(f, a, m, fa, flm, fm, left, level + 1) + adaptiveSimpson(f, m, b, fm, frm, fb, right, level + 1);
    }

    TransferFunction mTf;
    std::vector<double> mKnots;
    bool mAbsorbs = false, mEmits = false;
};

} // namespace

std::shared_ptr<const Medium> transferMedium(const TransferFunction& tf) { return std::make_shared<TransferMedium>(tf); }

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

} // namespace brume
