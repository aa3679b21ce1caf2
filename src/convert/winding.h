// Private to src/convert: the generalized winding number of a triangle mesh (Jacobson et al. 2013, "Robust
// inside-outside segmentation using generalized winding numbers"), evaluated hierarchically as in Barill et
// al. 2018 ("Fast winding numbers for soups and clouds"), and the level set of an open or non-manifold mesh
// whose inside it decides.
#pragma once
#include "dense.h"

#include <openvdb/openvdb.h>

#include <glm/glm.hpp>

#include <cstdint>
#include <vector>

namespace brume {

// w(p): the signed solid angle the triangles subtend at p, over 4 pi. 1 inside a closed outward-facing
// mesh, 0 outside it, -1 inside an inside-out one; near a hole it passes smoothly from one to the other.
class WindingNumber {
public:
    WindingNumber(const std::vector<glm::vec3>& points, const std::vector<glm::uvec3>& triangles);

    // A bounding-volume hierarchy walk: a node whose centre is farther than beta x its radius from p counts
    // by three terms of its Taylor expansion about its centroid (the dipole of its area-weighted normal sum,
    // then its first and second moments); nearer triangles count exactly.
    double at(const glm::dvec3& p, double beta = 2.0) const;
    // Every triangle's exact solid angle (Van Oosterom and Strackee 1983), for tests.
    double exact(const glm::dvec3& p) const;
    // A bound on |grad w| over the box [lo, hi], which is at least `clearance` from every triangle (0 when
    // that is not known; infinite where the net boundary may meet the box). Off the surface, grad w is the
    // Biot-Savart integral over the mesh's net boundary (the edges that do not cancel, counted with
    // multiplicity): |grad w| <= (1 / 4 pi) x the sum over them of length / distance^2. Across the surface
    // w also jumps (jump()), by whole numbers.
    double gradientBound(const glm::dvec3& lo, const glm::dvec3& hi, double clearance) const;
    double boundaryLength() const { return mNodes.empty() ? 0.0 : mNodes[0].boundary; }

    // A lower bound on the distance from the box [lo, hi] to the surface (0 where a triangle may meet it).
    double gap(const glm::dvec3& lo, const glm::dvec3& hi) const;
    // Whether a triangle may meet the box (its box does and its plane does not pass it by): cheaper than gap().
    bool meets(const glm::dvec3& lo, const glm::dvec3& hi) const;
    void triangleBox(uint32_t i, glm::dvec3& lo, glm::dvec3& hi) const
    {
        lo = glm::min(mTri[i].a, glm::min(mTri[i].b, mTri[i].c));
        hi = glm::max(mTri[i].a, glm::max(mTri[i].b, mTri[i].c));
    }
    // The triangles whose boxes meet the box [lo, hi] (indices for jump()).
    void trianglesIn(const glm::dvec3& lo, const glm::dvec3& hi, std::vector<uint32_t>& out) const;
    // The jump of w from u to v: across each triangle of `near` the segment crosses, +1 going against its
    // normal and -1 with it (a triangle's solid angle jumps by 4 pi there). `near` must hold every triangle
    // the segment meets. False where the segment grazes an edge or a vertex, ends on a triangle or lies in
    // its plane: there the count is not decidable.
    bool jump(const std::vector<uint32_t>& near, const glm::dvec3& u, const glm::dvec3& v, int& count) const;

private:
    struct Node {
        glm::dvec3 lo{0.0}, hi{0.0};  // box of the node's triangles
        glm::dvec3 centre{0.0};       // their area-weighted centroid
        glm::dvec3 normal{0.0};       // N: sum of area x unit normal
        glm::dmat3 moment{0.0};       // sum of N_t (centroid_t - centre)^T over its triangles
        glm::dmat3 second[3] = {glm::dmat3(0.0), glm::dmat3(0.0), glm::dmat3(0.0)};  // sum of n_t[i] x the
                                                   // second moment of triangle t about centre, i = 0, 1, 2
        double radius = 0;       // every corner lies within it of centre
        double area = 0;         // sum of the triangles' areas
        double boundary = 0;     // length of net boundary edges assigned to its triangles
        uint32_t first = 0, count = 0;  // leaf: triangles [first, first + count) of mTri
        uint32_t child = 0;      // inner node: children child and child + 1; 0 for a leaf
    };
    struct Tri {
        glm::dvec3 a, b, c;
        double boundary;  // length of the net boundary edges assigned to this triangle
    };
    void build(uint32_t node, uint32_t first, uint32_t count);
    std::vector<Node> mNodes;
    std::vector<Tri> mTri;
};

// The narrow-band level set (voxel size vs, half width in voxels, world units; inside -background, outside
// +background) of a mesh whose inside is where |w| >= 1/2: OpenVDB's unsigned distance signed by w in the
// band, and w over blocks of the rest, within the mesh's box. |w|, so that a mesh inside out as a whole
// (w = -1 inside) keeps its inside; 1/2, halfway between inside and outside, is where w crosses a hole.
// Open and non-manifold meshes get a definite inside this way, the same at every voxel size.
openvdb::FloatGrid::Ptr windingLevelSet(const TriMesh& m, double vs, double halfWidth);

} // namespace brume
