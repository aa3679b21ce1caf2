// One grid's values along one ray, recorded from its hierarchical DDA: the segments (constant runs and
// trilinear cells) in order, each with the exact integral up to it. The layered integrator (layered.h)
// records one per layer and then asks for values and integrals at any t, cutting the ray where any
// layer's segments end.
#pragma once
#include "brume/core/filter.h"
#include "brume/traverse/hdda.h"

#include <vector>

namespace brume {

struct Volume;
struct WalkCounters;

class RayProfile {
public:
    void clear() { mSegs.clear(); }
    void addConstant(double t0, double t1, float v);
    void addCell(double t0, double t1, const Coord& ijk, const float* c, const CellRay& r);
    // Every lookup takes a cursor (a segment index, 0 to begin with) that it moves to t's segment: lookups
    // at nearby t, as an integrator makes them going along the ray, cost O(1).
    // Integral of the value from the ray's start to t (r: the grid's cell-space ray).
    double to(double t, const CellRay& r, size_t& cursor) const;
    // The value at t (0 outside every segment).
    double value(double t, const CellRay& r, size_t& cursor) const;
    // The value at t of the segment that holds `inside` (0 where none does): at a segment's end, its own
    // limit rather than its neighbour's value (they differ for the nearest filter).
    double valueIn(double t, double inside, const CellRay& r, size_t& cursor) const;
    // Whether some segment holds t.
    bool covers(double t, size_t& cursor) const;
    // Whether t lies in a constant segment.
    bool constantAt(double t, size_t& cursor) const;
    // Appends every segment's ends.
    void boundaries(std::vector<double>& out) const;
    // Appends the t inside each segment where the value crosses one of `knots` (the value is a cubic in t
    // in a trilinear cell, constant elsewhere), to about 1e-14 of the segment.
    void crossings(const std::vector<double>& knots, const CellRay& r, std::vector<double>& out) const;
    bool empty() const { return mSegs.empty(); }

private:
    struct Seg {
        double t0, t1;
        double before, total;  // the integral up to t0, and over the segment
        bool constant;
        float v;
        Coord ijk;
        float c[8];
    };
    const Seg* segmentBefore(double t, size_t& cursor) const;  // the last segment starting at or before t
    void add(const Seg& s);
    std::vector<Seg> mSegs;
};

// Records grid `vol` along the cell-space ray r over [tmin, tmax] into `profile` (its integrals from tmin),
// stopping after the segment where the integral reaches `stopAt`. Returns the t where it stopped (infinity
// when it did not).
double recordProfile(const Volume& vol, Filter filter, const CellRay& r, double stopAt, double tmin, double tmax,
                     RayProfile& profile, WalkCounters& counters);

} // namespace brume
