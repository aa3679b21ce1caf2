// Private to src/render: one ray's compositing of its pieces, for every kernel that composites pieces in
// ray order (the layered exact walk, the layered and motion marches, pre-integration, isosurfaces).
#pragma once
#include "brume/render/integrator.h"

#include <glm/glm.hpp>

#include <algorithm>
#include <vector>

namespace brume {

// Pieces (their own radiance and transmittance) in ray order. Front to back on associated colour:
// L += T own, T *= Tp, opaque once every channel's T is below the threshold (the unit-free stop). Back to
// front: the pieces kept and composited from the far end, C = L_i + T_i C (the lecture's operator; no
// early stop, the far end is not known to be hidden until the front is composited).
class Compositor {
public:
    Compositor(bool backToFront, double threshold) : mBackToFront(backToFront), mThreshold(threshold) { kept().clear(); }
    void add(const glm::dvec3& own, const glm::dvec3& Tp)
    {
        if (mBackToFront) kept().push_back({own, Tp});
        else mRes.L += mRes.T * own;
        mRes.T *= Tp;
    }
    // A surface of this opacity and colour: L += T a colour, T *= 1 - a.
    void addSurface(double opacity, const glm::dvec3& colour)
    {
        if (mBackToFront) kept().push_back({opacity * colour, glm::dvec3(1.0 - opacity)});
        else mRes.L += mRes.T * opacity * colour;
        mRes.T *= 1.0 - opacity;
    }
    bool opaque() const { return !mBackToFront && std::max(mRes.T.x, std::max(mRes.T.y, mRes.T.z)) < mThreshold; }
    // The ray's colour and transmittance so far (front to back, also after an early stop) or from the far end.
    RayResult result() const
    {
        if (!mBackToFront) return mRes;
        RayResult r;
        glm::dvec3 C(0.0);
        const std::vector<Piece>& k = kept();
        for (auto it = k.rbegin(); it != k.rend(); ++it) C = it->L + it->T * C;
        r.L = C;
        r.T = mRes.T;
        return r;
    }

private:
    struct Piece {
        glm::dvec3 L, T;
    };
    static std::vector<Piece>& kept()  // one per thread, reused from ray to ray
    {
        thread_local std::vector<Piece> k;
        return k;
    }
    bool mBackToFront;
    double mThreshold;
    RayResult mRes;
};

} // namespace brume
