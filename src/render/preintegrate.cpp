#include "brume/render/preintegrate.h"
#include "brume/render/medium.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace brume {
namespace {

// Gauss-Legendre nodes and weights on [0, 1], 4 points.
constexpr double kX[4] = {0.06943184420297371, 0.33000947820757187, 0.66999052179242813, 0.93056815579702629};
constexpr double kW[4] = {0.17392742256872693, 0.32607257743127307, 0.32607257743127307, 0.17392742256872693};

void integrateSegment(const Medium& medium, const std::vector<double>& knots, double sf, double sb, double h, glm::dvec3& tau,
             glm::dvec3& light)
{
    // Pieces between the knots the value crosses: inside each the provider is smooth in u.
    double cuts[66];
    int n = 0;
    cuts[n++] = 0.0;
    if (sf != sb)
        for (double k : knots) {
            const double u = (k - sf) / (sb - sf);
            if (u > 0.0 && u < 1.0 && n < 64) cuts[n++] = u;
        }
    cuts[n++] = 1.0;
    std::sort(cuts, cuts + n);
    tau = glm::dvec3(0.0);
    light = glm::dvec3(0.0);
    // The provider's own depth over a piece of the value (exact for a transfer function's extinction, which
    // is linear in u between knots; adaptive with a unit distance).
    const std::function<double(double)> value = [&](double u) { return sf + (sb - sf) * u; };
    for (int p = 0; p + 1 < n; ++p) {
        const double u0 = cuts[p], u1 = cuts[p + 1];
        if (!(u1 > u0)) continue;
        // Three sub-pieces, each with 4-point Gauss-Legendre for the emission against the depth from the
        // segment's front (itself by Gauss-Legendre from the sub-piece's start).
        for (int s = 0; s < 3; ++s) {
            const double a = u0 + (u1 - u0) * s / 3.0, b = u0 + (u1 - u0) * (s + 1) / 3.0, len = b - a;
            for (int i = 0; i < 4; ++i) {
                const double u = a + kX[i] * len;
                const glm::dvec3 before = tau + h * medium.depth(value, a, u);
                light += kW[i] * len * h * medium.emission(sf + (sb - sf) * u) * glm::exp(-before);
            }
            tau += h * medium.depth(value, a, b);
        }
    }
}

} // namespace

void preintegrateSegment(const Medium& medium, double sf, double sb, double h, glm::dvec3& tau, glm::dvec3& light)
{
    integrateSegment(medium, medium.knots(), sf, sb, h, tau, light);
}

PreIntegrationTable::PreIntegrationTable(const Medium& medium, double vmax, double h, int n)
    : mN(std::max(2, n)), mVmax(vmax > 0.0 ? vmax : 1.0), mH(h), mScale((mN - 1) / mVmax), mEntries(size_t(mN) * size_t(mN))
{
    const std::vector<double> knots = medium.knots();
    tbb::parallel_for(0, mN, [&](int f) {
        for (int b = 0; b < mN; ++b) {
            Entry& e = mEntries[size_t(f) * size_t(mN) + size_t(b)];
            integrateSegment(medium, knots, f / mScale, b / mScale, mH, e.tau, e.light);
        }
    });
}

void PreIntegrationTable::lookup(double sf, double sb, glm::dvec3& tau, glm::dvec3& light) const
{
    const double x = std::clamp(sf * mScale, 0.0, double(mN - 1)), y = std::clamp(sb * mScale, 0.0, double(mN - 1));
    const int i = std::min(int(x), mN - 2), j = std::min(int(y), mN - 2);
    const double fx = x - i, fy = y - j;
    const Entry* row0 = &mEntries[size_t(i) * size_t(mN) + size_t(j)];
    const Entry* row1 = row0 + mN;
    const double w00 = (1 - fx) * (1 - fy), w01 = (1 - fx) * fy, w10 = fx * (1 - fy), w11 = fx * fy;
    tau = w00 * row0[0].tau + w01 * row0[1].tau + w10 * row1[0].tau + w11 * row1[1].tau;
    light = w00 * row0[0].light + w01 * row0[1].light + w10 * row1[0].light + w11 * row1[1].light;
}

} // namespace brume
