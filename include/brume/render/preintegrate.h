// Pre-integrated classification (Engel, Kraus and Ertl 2001): for a fixed segment length h, a table over
// (front value, back value) of the segment's optical depth and emitted light, computed assuming the value
// is linear along the segment. A march then reads one entry per segment instead of sampling the provider,
// so narrow peaks of the transfer function between two samples are not missed; its error is that
// assumption (a trilinear cell's value is a cubic) plus the table's resolution (bilinear between entries).
#pragma once
#include <glm/glm.hpp>

#include <vector>

namespace brume {

class Medium;

class PreIntegrationTable {
public:
    // n x n entries for values 0..vmax (values above vmax read the last entry), segments of length h.
    PreIntegrationTable(const Medium& medium, double vmax, double h, int n);
    // The segment whose value goes linearly from sf to sb: optical depth and the light it sends towards its
    // front (associated, not yet attenuated by what lies in front), bilinear between entries.
    void lookup(double sf, double sb, glm::dvec3& tau, glm::dvec3& light) const;
    double segment() const { return mH; }
    int size() const { return mN; }

private:
    struct Entry {
        glm::dvec3 tau, light;
    };
    int mN;
    double mVmax, mH, mScale;
    std::vector<Entry> mEntries;  // [front * n + back]
};

// One entry computed directly (what the table holds at its grid points): the segment from sf to sb, split
// where the value crosses the provider's knots; the depth from the provider (exact for a transfer function),
// the light by 4-point Gauss-Legendre on each third of a piece: ~1e-10, far below the method's own error
// (tests/render/dvr_methods_test.cpp).
void preintegrateSegment(const Medium& medium, double sf, double sb, double h, glm::dvec3& tau, glm::dvec3& light);

} // namespace brume
