#include "winding.h"

#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/tools/Prune.h>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace brume {
namespace {

constexpr double kFourPi = 4.0 * M_PI;
constexpr uint32_t kLeafTriangles = 8;

// The signed solid angle of triangle abc seen from p (Van Oosterom and Strackee 1983): positive from
// behind, the side its normal (b - a) x (c - a) points away from.
double solidAngle(const glm::dvec3& a0, const glm::dvec3& b0, const glm::dvec3& c0, const glm::dvec3& p)
{
    const glm::dvec3 a = a0 - p, b = b0 - p, c = c0 - p;
    const double la = glm::length(a), lb = glm::length(b), lc = glm::length(c);
    const double num = glm::dot(a, glm::cross(b, c));
    const double den = la * lb * lc + glm::dot(a, b) * lc + glm::dot(a, c) * lb + glm::dot(b, c) * la;
    return 2.0 * std::atan2(num, den);
}

double boxGap(const glm::dvec3& lo0, const glm::dvec3& hi0, const glm::dvec3& lo1, const glm::dvec3& hi1)
{
    return glm::length(glm::max(glm::dvec3(0.0), glm::max(lo0 - hi1, lo1 - hi0)));
}

// A lower bound on the distance from triangle t to the box: its box's gap, or how far the box lies off
// the triangle's plane when it lies wholly on one side.
double triangleGap(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c, const glm::dvec3& lo, const glm::dvec3& hi)
{
    const double g = boxGap(glm::min(a, glm::min(b, c)), glm::max(a, glm::max(b, c)), lo, hi);
    glm::dvec3 n = glm::cross(b - a, c - a);
    const double len = glm::length(n);
    if (!(len > 0.0)) return g;
    n /= len;
    // The box's corners' signed distances to the plane span centre +- the half extent projected on n.
    const double mid = glm::dot(0.5 * (lo + hi) - a, n), half = glm::dot(0.5 * (hi - lo), glm::abs(n));
    return std::max(g, std::abs(mid) - half);
}

} // namespace

WindingNumber::WindingNumber(const std::vector<glm::vec3>& points, const std::vector<glm::uvec3>& triangles)
{
    // The net boundary: each edge's traversals summed (+1 from its lower vertex index, -1 the other way).
    // Two triangles that share an edge and agree in orientation cancel on it; what is left (open edges,
    // edges of three or more triangles, edges where orientation flips) is where w can change off the surface.
    struct Edge {
        uint64_t key;
        int sign;
        uint32_t tri;
    };
    std::vector<Edge> edges;
    edges.reserve(triangles.size() * 3);
    for (uint32_t t = 0; t < triangles.size(); ++t)
        for (int e = 0; e < 3; ++e) {
            const uint32_t a = triangles[t][e], b = triangles[t][(e + 1) % 3];
            edges.push_back({uint64_t(std::min(a, b)) << 32 | std::max(a, b), a < b ? 1 : -1, t});
        }
    std::sort(edges.begin(), edges.end(), [](const Edge& x, const Edge& y) { return x.key < y.key; });
    std::vector<double> open(triangles.size(), 0.0);
    for (size_t i = 0; i < edges.size();) {
        size_t j = i;
        int net = 0;
        for (; j < edges.size() && edges[j].key == edges[i].key; ++j) net += edges[j].sign;
        if (net != 0) {
            const glm::dvec3 a(points[edges[i].key >> 32]), b(points[edges[i].key & 0xffffffffu]);
            open[edges[i].tri] += std::abs(net) * glm::length(b - a);
        }
        i = j;
    }
    mTri.reserve(triangles.size());
    for (uint32_t t = 0; t < triangles.size(); ++t)
        mTri.push_back({glm::dvec3(points[triangles[t].x]), glm::dvec3(points[triangles[t].y]), glm::dvec3(points[triangles[t].z]), open[t]});
    if (mTri.empty()) return;
    mNodes.reserve(2 * mTri.size() / kLeafTriangles + 2);
    mNodes.emplace_back();
    build(0, 0, uint32_t(mTri.size()));
}

// Node `node` over triangles [first, first + count): its moments, then a median split on the longest axis
// of the triangles' centroids.
void WindingNumber::build(uint32_t node, uint32_t first, uint32_t count)
{
    Node n;
    n.first = first;
    n.count = count;
    n.lo = glm::dvec3(std::numeric_limits<double>::max());
    n.hi = -n.lo;
    glm::dvec3 weighted(0.0), clo = n.lo, chi = n.hi;
    for (uint32_t i = first; i < first + count; ++i) {
        const Tri& t = mTri[i];
        const glm::dvec3 cross = 0.5 * glm::cross(t.b - t.a, t.c - t.a), centroid = (t.a + t.b + t.c) / 3.0;
        const double area = glm::length(cross);
        n.normal += cross;
        n.area += area;
        n.boundary += t.boundary;
        weighted += area * centroid;
        n.lo = glm::min(n.lo, glm::min(t.a, glm::min(t.b, t.c)));
        n.hi = glm::max(n.hi, glm::max(t.a, glm::max(t.b, t.c)));
        clo = glm::min(clo, centroid);
        chi = glm::max(chi, centroid);
    }
    n.centre = n.area > 0.0 ? weighted / n.area : 0.5 * (n.lo + n.hi);
    for (uint32_t i = first; i < first + count; ++i) {
        const Tri& t = mTri[i];
        n.radius = std::max({n.radius, glm::length(t.a - n.centre), glm::length(t.b - n.centre), glm::length(t.c - n.centre)});
        // Over a triangle, x - c integrates to its area times (centroid - c), and (x - c)(x - c)^T to
        // area / 12 x (the sum of e e^T over its corners e = corner - c, plus s s^T, s the sum of the e).
        const glm::dvec3 N = 0.5 * glm::cross(t.b - t.a, t.c - t.a), ea = t.a - n.centre, eb = t.b - n.centre, ec = t.c - n.centre;
        n.moment += glm::outerProduct(N, (ea + eb + ec) / 3.0);
        const glm::dvec3 sum = ea + eb + ec;
        const glm::dmat3 Q = (glm::outerProduct(ea, ea) + glm::outerProduct(eb, eb) + glm::outerProduct(ec, ec) + glm::outerProduct(sum, sum)) / 12.0;
        for (int k = 0; k < 3; ++k) n.second[k] += N[k] * Q;  // N / area = n, times the area in Q
    }
    if (count <= kLeafTriangles) {
        mNodes[node] = n;
        return;
    }
    const glm::dvec3 ext = chi - clo;
    const int axis = ext.x >= ext.y && ext.x >= ext.z ? 0 : ext.y >= ext.z ? 1 : 2;
    const uint32_t half = count / 2;
    std::nth_element(mTri.begin() + first, mTri.begin() + first + half, mTri.begin() + first + count,
                     [axis](const Tri& x, const Tri& y) { return x.a[axis] + x.b[axis] + x.c[axis] < y.a[axis] + y.b[axis] + y.c[axis]; });
    n.child = uint32_t(mNodes.size());
    mNodes.resize(mNodes.size() + 2);
    mNodes[node] = n;
    build(n.child, first, half);
    build(n.child + 1, first + half, count - half);
}

double WindingNumber::at(const glm::dvec3& p, double beta) const
{
    if (mNodes.empty()) return 0.0;
    double w = 0.0;
    uint32_t stack[128];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
        const Node& n = mNodes[stack[--top]];
        const glm::dvec3 d = n.centre - p;
        const double r2 = glm::dot(d, d), r = std::sqrt(r2);
        if (r > beta * n.radius) {
            // The kernel K(y) = y / |y|^3 (y = x - p) about y = d: K(d) . N, plus grad K : moment with
            // grad K = (I - 3 u u^T) / r^3, plus 1/2 hess K : second with
            // hess K_ijk = -3 (delta_ij d_k + delta_ik d_j + delta_jk d_i) / r^5 + 15 d_i d_j d_k / r^7.
            const glm::dvec3 u = d / r;
            const double trace = n.moment[0][0] + n.moment[1][1] + n.moment[2][2];
            double rows = 0.0, traces = 0.0, cubic = 0.0;
            for (int k = 0; k < 3; ++k) {
                const glm::dvec3 Su = n.second[k] * u;
                rows += Su[k] * r;
                traces += d[k] * (n.second[k][0][0] + n.second[k][1][1] + n.second[k][2][2]);
                cubic += d[k] * glm::dot(u, Su);
            }
            w += (glm::dot(n.normal, d) + (trace - 3.0 * glm::dot(u, n.moment * u))) / (r2 * r) +
                 0.5 * (-3.0 * (2.0 * rows + traces) / (r2 * r2 * r) + 15.0 * cubic / (r2 * r2 * r));
            continue;
        }
        if (n.child == 0) {
            for (uint32_t i = n.first; i < n.first + n.count; ++i) w += solidAngle(mTri[i].a, mTri[i].b, mTri[i].c, p);
            continue;
        }
        stack[top++] = n.child;
        stack[top++] = n.child + 1;
    }
    return w / kFourPi;
}

double WindingNumber::exact(const glm::dvec3& p) const
{
    double w = 0.0;
    for (const Tri& t : mTri) w += solidAngle(t.a, t.b, t.c, p);
    return w / kFourPi;
}

double WindingNumber::gradientBound(const glm::dvec3& lo, const glm::dvec3& hi, double clearance) const
{
    if (mNodes.empty() || mNodes[0].boundary == 0.0) return 0.0;
    double sum = 0.0;
    uint32_t stack[128];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
        const Node& n = mNodes[stack[--top]];
        if (n.boundary == 0.0) continue;
        const double dist = std::max(clearance, boxGap(n.lo, n.hi, lo, hi));
        // A node small against its distance is bounded as a whole (its edges are no nearer than its box).
        if (n.child == 0 || glm::length(n.hi - n.lo) < 0.5 * dist) {
            if (!(dist > 0.0)) return std::numeric_limits<double>::infinity();
            sum += n.boundary / (dist * dist);
            continue;
        }
        stack[top++] = n.child;
        stack[top++] = n.child + 1;
    }
    return sum / kFourPi;
}

double WindingNumber::gap(const glm::dvec3& lo, const glm::dvec3& hi) const
{
    double best = std::numeric_limits<double>::infinity();
    if (mNodes.empty()) return best;
    uint32_t stack[128];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
        const Node& n = mNodes[stack[--top]];
        const double g = boxGap(n.lo, n.hi, lo, hi);
        if (g >= best) continue;
        if (n.child == 0) {
            for (uint32_t i = n.first; i < n.first + n.count; ++i) {
                const Tri& t = mTri[i];
                best = std::min(best, std::max(0.0, triangleGap(t.a, t.b, t.c, lo, hi)));
            }
            if (best == 0.0) return 0.0;
            continue;
        }
        stack[top++] = n.child;
        stack[top++] = n.child + 1;
    }
    return best;
}

bool WindingNumber::meets(const glm::dvec3& lo, const glm::dvec3& hi) const
{
    if (mNodes.empty()) return false;
    uint32_t stack[128];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
        const Node& n = mNodes[stack[--top]];
        if (boxGap(n.lo, n.hi, lo, hi) > 0.0) continue;
        if (n.child == 0) {
            for (uint32_t i = n.first; i < n.first + n.count; ++i)
                if (!(triangleGap(mTri[i].a, mTri[i].b, mTri[i].c, lo, hi) > 0.0)) return true;
            continue;
        }
        stack[top++] = n.child;
        stack[top++] = n.child + 1;
    }
    return false;
}

void WindingNumber::trianglesIn(const glm::dvec3& lo, const glm::dvec3& hi, std::vector<uint32_t>& out) const
{
    out.clear();
    if (mNodes.empty()) return;
    uint32_t stack[128];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
        const Node& n = mNodes[stack[--top]];
        if (glm::any(glm::lessThan(n.hi, lo)) || glm::any(glm::greaterThan(n.lo, hi))) continue;
        if (n.child == 0) {
            for (uint32_t i = n.first; i < n.first + n.count; ++i) {
                const Tri& t = mTri[i];
                const glm::dvec3 tlo = glm::min(t.a, glm::min(t.b, t.c)), thi = glm::max(t.a, glm::max(t.b, t.c));
                if (!glm::any(glm::lessThan(thi, lo)) && !glm::any(glm::greaterThan(tlo, hi))) out.push_back(i);
            }
            continue;
        }
        stack[top++] = n.child;
        stack[top++] = n.child + 1;
    }
}

bool WindingNumber::jump(const std::vector<uint32_t>& near, const glm::dvec3& u, const glm::dvec3& v, int& count) const
{
    // Moller-Trumbore in double on float corners: rounding is near 1e-16 relative, so a margin of 1e-9 in
    // the barycentric coordinates and the segment parameter separates clear crossings from grazing ones.
    constexpr double eps = 1e-9;
    const glm::dvec3 dir = v - u, slo = glm::min(u, v), shi = glm::max(u, v);
    count = 0;
    for (uint32_t i : near) {
        const Tri& t = mTri[i];
        if (glm::any(glm::lessThan(glm::max(t.a, glm::max(t.b, t.c)), slo)) || glm::any(glm::greaterThan(glm::min(t.a, glm::min(t.b, t.c)), shi)))
            continue;
        const glm::dvec3 e1 = t.b - t.a, e2 = t.c - t.a, pv = glm::cross(dir, e2), tv = u - t.a;
        const double det = glm::dot(e1, pv);  // -dir . (e1 x e2)
        const double scale = glm::length(e1) * glm::length(e2) * glm::length(dir);
        if (std::abs(det) <= eps * scale) {
            // Parallel to the plane: undecidable only when in it (the boxes already overlap).
            const glm::dvec3 n = glm::cross(e1, e2);
            if (std::abs(glm::dot(tv, n)) <= eps * glm::length(n) * (glm::length(e1) + glm::length(dir))) return false;
            continue;
        }
        const glm::dvec3 qv = glm::cross(tv, e1);
        const double a = glm::dot(tv, pv) / det, b = glm::dot(dir, qv) / det, s = glm::dot(e2, qv) / det;
        if (a < -eps || b < -eps || a + b > 1.0 + eps || s < -eps || s > 1.0 + eps) continue;
        if (a < eps || b < eps || a + b > 1.0 - eps || s < eps || s > 1.0 - eps) return false;
        count += det > 0.0 ? 1 : -1;
    }
    return true;
}

namespace {

using openvdb::Coord;
using openvdb::FloatGrid;
using Leaf = openvdb::FloatTree::LeafNodeType;

// How far an evaluated w is trusted: decisions taken from one value for other points (a block, a walk)
// keep this much more margin from 1/2 than the variation bound alone asks.
constexpr double kTrust = 0.05;

glm::dvec3 world(const Coord& c, double vs) { return glm::dvec3(c.x(), c.y(), c.z()) * vs; }

// One band leaf. w is evaluated at one voxel and carried to the others along a walk between neighbours,
// adding the jumps across the triangles each step crosses; the rest of the change is at most the gradient
// bound per unit length (taken over each 4^3 quarter of the leaf, so that a hole spoils only the quarters
// it is near). Where that leaves w too near 1/2 to decide, or a step grazes an edge, w is evaluated afresh.
// Active voxels get their unsigned distance signed, inactive ones +-background.
void signLeaf(Leaf& leaf, const WindingNumber& wn, double vs, float bg, std::vector<uint32_t>& near)
{
    float* val = leaf.buffer().data();
    std::array<double, Leaf::SIZE> w;      // w, evaluated or carried
    std::array<double, Leaf::SIZE> drift;  // the most w can have changed since it was evaluated
    std::array<bool, Leaf::SIZE> done{};
    std::array<uint16_t, Leaf::SIZE> queue;
    const glm::dvec3 lo = world(leaf.origin(), vs), hi = world(leaf.origin().offsetBy(Leaf::DIM - 1), vs);
    wn.trianglesIn(lo - 1e-6 * vs, hi + 1e-6 * vs, near);
    double G[8];  // per quarter, over its voxels' cells (which hold every step that touches it)
    for (int q = 0; q < 8; ++q) {
        const glm::dvec3 qlo = lo + glm::dvec3(q & 1 ? 4 : 0, q & 2 ? 4 : 0, q & 4 ? 4 : 0) * vs - 0.5 * vs;
        G[q] = wn.gradientBound(qlo, qlo + 4.0 * vs, 0.0);  // infinite where the net boundary meets it
    }
    // The voxels whose cells a near triangle's box meets: a step between two others crosses nothing.
    std::array<bool, Leaf::SIZE> touched{};
    for (uint32_t t : near) {
        glm::dvec3 tlo, thi;
        wn.triangleBox(t, tlo, thi);
        const glm::ivec3 a = glm::clamp(glm::ivec3(glm::floor((tlo - lo) / vs - 0.5)), 0, 7);  // cells are closed
        const glm::ivec3 b = glm::clamp(glm::ivec3(glm::floor((thi - lo) / vs + 0.5)), 0, 7);
        for (int x = a.x; x <= b.x; ++x)
            for (int y = a.y; y <= b.y; ++y)
                for (int z = a.z; z <= b.z; ++z) touched[x << 6 | y << 3 | z] = true;
    }
    auto quarter = [](int i) { return (i >> 8 & 1) | (i >> 4 & 2) | (i & 4); };  // x >> 2, y >> 2, z >> 2
    auto point = [&](int i) { return world(leaf.offsetToGlobalCoord(openvdb::Index(i)), vs); };
    auto decide = [&](int i) {
        const float d = leaf.isValueOn(openvdb::Index(i)) ? std::abs(val[i]) : bg;
        val[i] = std::abs(w[i]) >= 0.5 ? -d : d;
        done[i] = true;
    };
    size_t head = 0, tail = 0;
    for (int seed = 0; seed < int(Leaf::SIZE); ++seed) {
        if (done[seed]) continue;
        w[seed] = wn.at(point(seed));
        drift[seed] = 0.0;
        decide(seed);
        queue[tail++] = uint16_t(seed);
        while (head < tail) {
            const int i = queue[head++];
            const int x = i >> 6, y = (i >> 3) & 7, z = i & 7;
            const int nb[6][3] = {{x - 1, y, z}, {x + 1, y, z}, {x, y - 1, z}, {x, y + 1, z}, {x, y, z - 1}, {x, y, z + 1}};
            for (const auto& q : nb) {
                if (q[0] < 0 || q[0] > 7 || q[1] < 0 || q[1] > 7 || q[2] < 0 || q[2] > 7) continue;
                const int j = q[0] << 6 | q[1] << 3 | q[2];
                const double step = vs * std::max(G[quarter(i)], G[quarter(j)]);
                int count = 0;
                if (done[j] || !std::isfinite(step) || ((touched[i] || touched[j]) && !wn.jump(near, point(i), point(j), count)))
                    continue;
                w[j] = w[i] + count;
                drift[j] = drift[i] + step;
                if (std::abs(std::abs(w[j]) - 0.5) <= drift[j] + kTrust) {
                    w[j] = wn.at(point(j));
                    drift[j] = 0.0;
                }
                decide(j);
                queue[tail++] = uint16_t(j);
            }
        }
    }
}

// A box of 2^log2 voxels a side at `origin` (a tile or part of one: no band voxel in it).
struct Box {
    Coord origin;
    int log2;
};

// Decides boxes outside the band, descending where it cannot: a box no triangle meets is inside (or
// outside) whole when w at its centre is farther from 1/2 than the gradient bound times its half-diagonal
// (plus kTrust). What is inside goes to `fills`; nothing is inside outside the domain (the mesh's box and
// its band).
struct Classify {
    const WindingNumber& wn;
    double vs;
    openvdb::CoordBBox domain;
    tbb::enumerable_thread_specific<std::vector<Box>>& fills;

    void operator()(const Coord& o, int log2) const
    {
        const openvdb::CoordBBox box(o, o.offsetBy((1 << log2) - 1));
        if (!box.hasOverlap(domain)) return;
        const glm::dvec3 lo = world(box.min(), vs), hi = world(box.max(), vs);  // its voxel centres' hull
        if (log2 == 0) {
            if (std::abs(wn.at(lo)) >= 0.5) fills.local().push_back({o, 0});
            return;
        }
        if (!wn.meets(lo, hi)) {
            double G = wn.gradientBound(lo, hi, 0.0);
            if (!std::isfinite(G)) G = wn.gradientBound(lo, hi, wn.gap(lo, hi));  // the net boundary is near
            const double slack = 0.5 * glm::length(hi - lo) * G + kTrust;
            const double m = std::abs(wn.at(0.5 * (lo + hi))) - 0.5;
            if (m > slack && domain.isInside(box)) {
                fills.local().push_back({o, log2});
                return;
            }
            if (-m > slack) return;
        }
        const int h = 1 << (log2 - 1);
        auto child = [&](int c) { (*this)(o.offsetBy(c & 1 ? h : 0, c & 2 ? h : 0, c & 4 ? h : 0), log2 - 1); };
        if (log2 >= 5) tbb::parallel_for(0, 8, child);
        else
            for (int c = 0; c < 8; ++c) child(c);
    }
};

} // namespace

FloatGrid::Ptr windingLevelSet(const TriMesh& m, double vs, double halfWidth)
{
    auto xf = openvdb::math::Transform::createLinearTransform(vs);
    std::vector<openvdb::Vec3s> pts;
    pts.reserve(m.points.size());
    for (const glm::vec3& p : m.points) pts.emplace_back(p.x, p.y, p.z);
    std::vector<openvdb::Vec3I> tris;
    tris.reserve(m.triangles.size());
    for (const glm::uvec3& t : m.triangles) tris.emplace_back(t.x, t.y, t.z);
    FloatGrid::Ptr grid = openvdb::tools::meshToUnsignedDistanceField<FloatGrid>(*xf, pts, tris, {}, float(halfWidth));
    openvdb::FloatTree& tree = grid->tree();
    const float bg = grid->background();
    const WindingNumber wn(m.points, m.triangles);

    // The band: every voxel of its leaves.
    std::vector<Leaf*> leaves;
    tree.getNodes(leaves);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, leaves.size()), [&](const tbb::blocked_range<size_t>& r) {
        std::vector<uint32_t> near;
        for (size_t i = r.begin(); i < r.end(); ++i) signLeaf(*leaves[i], wn, vs, bg, near);
    });

    // The rest: the tiles, and the root's empty regions, over the mesh's box and its band.
    glm::vec3 plo(std::numeric_limits<float>::max()), phi(-std::numeric_limits<float>::max());
    for (const glm::vec3& p : m.points) {
        plo = glm::min(plo, p);
        phi = glm::max(phi, p);
    }
    const int pad = int(std::ceil(halfWidth)) + 1;
    const openvdb::CoordBBox domain(Coord(int(std::floor(plo.x / vs)) - pad, int(std::floor(plo.y / vs)) - pad, int(std::floor(plo.z / vs)) - pad),
                                    Coord(int(std::ceil(phi.x / vs)) + pad, int(std::ceil(phi.y / vs)) + pad, int(std::ceil(phi.z / vs)) + pad));
    std::vector<Box> boxes;
    auto it = tree.cbeginValueOff();
    it.setMaxDepth(tree.treeDepth() - 2);  // above the leaves: tiles only
    for (; it; ++it) {
        openvdb::CoordBBox b;
        it.getBoundingBox(b);
        if (b.hasOverlap(domain)) boxes.push_back({b.min(), int(std::lround(std::log2(double(b.dim().x()))))});
    }
    const int rootLog2 = int(openvdb::FloatTree::RootNodeType::ChildNodeType::TOTAL);
    const int rootDim = 1 << rootLog2;
    for (int x = domain.min().x() & ~(rootDim - 1); x <= domain.max().x(); x += rootDim)
        for (int y = domain.min().y() & ~(rootDim - 1); y <= domain.max().y(); y += rootDim)
            for (int z = domain.min().z() & ~(rootDim - 1); z <= domain.max().z(); z += rootDim)
                if (tree.getValueDepth(Coord(x, y, z)) == -1) boxes.push_back({Coord(x, y, z), rootLog2});
    tbb::enumerable_thread_specific<std::vector<Box>> fills;
    const Classify classify{wn, vs, domain, fills};
    tbb::parallel_for(size_t(0), boxes.size(), [&](size_t i) { classify(boxes[i].origin, boxes[i].log2); });
    auto acc = grid->getAccessor();
    for (const std::vector<Box>& list : fills)
        for (const Box& b : list) {
            // The largest tile that divides the box: a root tile, an 8^3 or 128^3 tile, or voxels.
            const int level = b.log2 >= rootLog2 ? 3 : b.log2 >= 7 ? 2 : b.log2 >= 3 ? 1 : 0;
            const int step = level == 3 ? rootDim : level == 2 ? 128 : level == 1 ? 8 : 1, n = 1 << b.log2;
            for (int x = 0; x < n; x += step)
                for (int y = 0; y < n; y += step)
                    for (int z = 0; z < n; z += step) {
                        const Coord c = b.origin.offsetBy(x, y, z);
                        if (level == 0) acc.setValueOff(c, -bg);
                        else acc.addTile(openvdb::Index(level), c, -bg, false);
                    }
        }

    // Where w crosses 1/2 off the surface (a hole's cap) the sign changes between neighbours with no triangle
    // between them, and their distances (to the mesh, not to the cap) say nothing of where: both get +-h/2
    // (or less) and become active, so that the zero crossing lies midway, inside a narrow band.
    leaves.clear();
    tree.getNodes(leaves);
    struct Change {
        Coord c;
        float v;
    };
    tbb::enumerable_thread_specific<std::vector<Change>> changes;
    const float halfVoxel = float(0.5 * vs), jumpless = float(1.01 * vs);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, leaves.size()), [&](const tbb::blocked_range<size_t>& r) {
        openvdb::tree::ValueAccessor<const openvdb::FloatTree> ca(tree);
        std::vector<Change>& out = changes.local();
        std::vector<uint32_t> near;
        for (size_t l = r.begin(); l < r.end(); ++l) {
            const Leaf& leaf = *leaves[l];
            const float* val = leaf.buffer().data();
            bool listed = false;
            for (openvdb::Index i = 0; i < Leaf::SIZE; ++i) {
                const Coord c = leaf.offsetToGlobalCoord(i);
                const int x = int(i >> 6), y = int((i >> 3) & 7), z = int(i & 7);
                const int nb[6][4] = {{-1, 0, 0, x > 0}, {1, 0, 0, x < 7}, {0, -1, 0, y > 0}, {0, 1, 0, y < 7}, {0, 0, -1, z > 0}, {0, 0, 1, z < 7}};
                for (const auto& q : nb) {
                    const Coord d = c.offsetBy(q[0], q[1], q[2]);
                    const bool inLeaf = q[3] != 0;
                    const float a = val[i], b = inLeaf ? val[leaf.coordToOffset(d)] : ca.getValue(d);
                    // Values that can change sign between neighbours already put the crossing between them.
                    if ((a < 0.f) == (b < 0.f) || std::abs(a) + std::abs(b) <= jumpless) continue;
                    if (!listed) {  // the leaf's triangles, and its neighbours' within a voxel
                        wn.trianglesIn(world(leaf.origin(), vs) - vs, world(leaf.origin().offsetBy(Leaf::DIM), vs), near);
                        listed = true;
                    }
                    int count = 0;
                    if (!wn.jump(near, world(c, vs), world(d, vs), count) || count != 0) continue;
                    out.push_back({c, std::copysign(std::min(std::abs(a), halfVoxel), a)});
                    if (!inLeaf && !ca.probeConstLeaf(d)) out.push_back({d, std::copysign(std::min(std::abs(b), halfVoxel), b)});
                }
            }
        }
    });
    for (const std::vector<Change>& list : changes)
        for (const Change& ch : list)
            if (!acc.isValueOn(ch.c) || std::abs(ch.v) < std::abs(acc.getValue(ch.c))) acc.setValueOn(ch.c, ch.v);

    openvdb::tools::pruneLevelSet(tree);
    grid->setGridClass(openvdb::GRID_LEVEL_SET);
    return grid;
}

} // namespace brume
