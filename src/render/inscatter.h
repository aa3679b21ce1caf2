// Private to src/render: light scattered towards the camera over one piece of a camera ray, exact where
// the closed form holds and adaptive elsewhere.
//
// Over a piece starting at a, with u the camera optical depth from a (per channel), the in-scattered
// radiance per unit of the camera transmittance at a is
//     integral_0^A exp(-u) f(u) du,   f = albedo * phase * light radiance * transmittance to the light,
// since sigma_s rho dt = albedo du: the camera side is exact whatever the density does inside the piece.
// f comes from exact shadow rays at the piece's ends and middle; ln f is taken as the parabola through
// them, its distance w from the straight line between the ends kept to first order in e^w, which leaves
// the integral in closed form (the functions psi below). An exponential f (constant density with a shadow
// depth linear along the piece) is integrated exactly. Where ln f at the middle lies more than
// `tolerance` from that line (a kink in the shadow depth, or strong curvature), the piece is halved, up to
// `maxLevel` times. An accepted piece's relative error is about w^2 / 2 where ln f is smooth, and at most
// about 2 w where it has a kink; dense_scattering_test.cpp measures it against closed forms.
#pragma once
#include "brume/render/integrator.h"

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>

namespace brume {

struct SourceSample {
    double t = 0.0;
    glm::dvec3 f{0.0};  // the source at t, per unit extinction
};

// psi_n(x) = integral_0^1 s^n e^(-x s) ds, n = 0, 1, 2, stable for every x (a series near 0).
inline void psi012(double x, double& p0, double& p1, double& p2)
{
    if (std::abs(x) < 0.5) {
        // sum over k of (-x)^k / (k! (n + k + 1)), until a term is below 1e-17 (14 terms at |x| = 0.5)
        static constexpr double inv[17] = {1.0,       1.0 / 2,  1.0 / 3,  1.0 / 4,  1.0 / 5,  1.0 / 6,
                                           1.0 / 7,   1.0 / 8,  1.0 / 9,  1.0 / 10, 1.0 / 11, 1.0 / 12,
                                           1.0 / 13,  1.0 / 14, 1.0 / 15, 1.0 / 16, 1.0 / 17};
        double term = 1.0;
        p0 = p1 = p2 = 0.0;
        for (int k = 0; k < 15 && std::abs(term) > 1e-17; ++k) {
            p0 += term * inv[k];
            p1 += term * inv[k + 1];
            p2 += term * inv[k + 2];
            term *= -x * inv[k];
        }
        return;
    }
    const double e = std::exp(-x);
    p0 = -std::expm1(-x) / x;
    p1 = (1.0 - (1.0 + x) * e) / (x * x);
    p2 = (2.0 - (2.0 + x * (2.0 + x)) * e) / (x * x * x);
}

// integral_0^A e^(-u) F(u) du with F through fa (u = 0), fm (u = Am) and fb (u = A): where all three are
// positive, ln F is the parabola through them and e^(parabola - line) is taken to first order (exact for
// an exponential F, whose parabola is a line; the neglected term is at most w^2 / 2 of the piece, w the
// parabola's largest distance from the line); where one is 0, F is linear between the ends.
inline double pieceIntegral(double fa, double fm, double fb, double Am, double A)
{
    if (!(A > 0.0)) return 0.0;
    double p0, p1, p2;
    if (fa > 0.0 && fb > 0.0) {
        const double x = A + std::log(fa / fb);  // e^(-u) times the line through ln fa and ln fb
        psi012(x, p0, p1, p2);
        double c = 0.0;
        if (fm > 0.0 && Am > 0.0 && Am < A) {
            const double line = std::log(fa) + (std::log(fb) - std::log(fa)) * Am / A;
            c = (std::log(fm) - line) / (Am * (Am - A));  // ln F = line + c u (u - A)
        }
        return fa * A * (p0 + c * A * A * (p2 - p1));
    }
    psi012(A, p0, p1, p2);
    return fa * A * p0 + (fb - fa) * A * p1;
}

// In a grey medium (one optical depth for every channel) lit by a coloured light, the source's channels
// are one function of u times a colour. Then one channel's computation serves all three: true, with k the
// brightest channel, when the depths agree exactly and the channels' ratios agree to rounding.
inline bool oneShape(const glm::dvec3& fa, const glm::dvec3& fm, const glm::dvec3& fb, const glm::dvec3& Am, const glm::dvec3& A,
                     int& k)
{
    if (A.x != A.y || A.x != A.z || Am.x != Am.y || Am.x != Am.z) return false;
    k = fa.x >= fa.y ? (fa.x >= fa.z ? 0 : 2) : (fa.y >= fa.z ? 1 : 2);
    if (!(fa[k] > 0.0)) return false;
    const double rb = fb[k] / fa[k], rm = fm[k] / fa[k];
    for (int c = 0; c < 3; ++c) {
        if (c == k) continue;
        if (fa[c] == 0.0) {
            if (fb[c] != 0.0 || fm[c] != 0.0) return false;
            continue;
        }
        if (std::abs(fb[c] / fa[c] - rb) > 1e-13 * rb || std::abs(fm[c] / fa[c] - rm) > 1e-13 * rm) return false;
    }
    return true;
}

inline glm::dvec3 pieceIntegral(const glm::dvec3& fa, const glm::dvec3& fm, const glm::dvec3& fb, const glm::dvec3& Am,
                                const glm::dvec3& A)
{
    int k;
    if (oneShape(fa, fm, fb, Am, A, k)) return fa * pieceIntegral(1.0, fm[k] / fa[k], fb[k] / fa[k], Am[k], A[k]);
    return {pieceIntegral(fa.x, fm.x, fb.x, Am.x, A.x), pieceIntegral(fa.y, fm.y, fb.y, Am.y, A.y),
            pieceIntegral(fa.z, fm.z, fb.z, Am.z, A.z)};
}

// How far the source at the middle m lies from its interpolant between a and b, in ln f (relative where a
// value is 0); Am / A is where m lies in optical depth.
inline double sourceDeviation(const glm::dvec3& fa, const glm::dvec3& fm, const glm::dvec3& fb, const glm::dvec3& Am,
                              const glm::dvec3& A)
{
    double dev = 0.0;
    int k;
    const bool one = oneShape(fa, fm, fb, Am, A, k);
    for (int c = 0; c < 3; ++c) {
        if (!(A[c] > 0.0) || (one && c != k)) continue;
        double lam = std::clamp(Am[c] / A[c], 0.0, 1.0);
        if (fa[c] > 0.0 && fb[c] > 0.0 && fm[c] > 0.0)
            dev = std::max(dev, std::abs(std::log(fm[c]) - ((1.0 - lam) * std::log(fa[c]) + lam * std::log(fb[c]))));
        else if (fa[c] > 0.0 || fb[c] > 0.0 || fm[c] > 0.0)
            dev = std::max(dev, std::abs(fm[c] - ((1.0 - lam) * fa[c] + lam * fb[c])) / std::max({fa[c], fb[c], fm[c]}));
    }
    return dev;
}

// The in-scattered radiance over [a.t, b.t] per unit of the camera transmittance at a.t. A is the piece's
// camera optical depth; depth(t0, t1) gives it for any sub-piece, source(t) the source at t. `limited`
// counts pieces accepted at maxLevel.
template <class Source, class Depth>
glm::dvec3 inscatterPiece(const SourceSample& a, const SourceSample& b, const glm::dvec3& A, Source& source, Depth& depth,
                          const InscatterSettings& s, int level, uint64_t& limited)
{
    if (!(A.x > 0.0 || A.y > 0.0 || A.z > 0.0)) return glm::dvec3(0.0);
    const double tm = 0.5 * (a.t + b.t);
    const SourceSample m{tm, source(tm)};
    const glm::dvec3 Am = depth(a.t, tm);
    if (sourceDeviation(a.f, m.f, b.f, Am, A) <= s.tolerance) return pieceIntegral(a.f, m.f, b.f, Am, A);
    const glm::dvec3 Bm = depth(tm, b.t);
    if (level >= s.maxLevel) {
        ++limited;
        const glm::dvec3 none(0.0);  // two halves, each exponential between its ends
        return pieceIntegral(a.f, none, m.f, none, Am) + glm::exp(-Am) * pieceIntegral(m.f, none, b.f, none, Bm);
    }
    return inscatterPiece(a, m, Am, source, depth, s, level + 1, limited) +
           glm::exp(-Am) * inscatterPiece(m, b, Bm, source, depth, s, level + 1, limited);
}

// Whether a shadow ray from cell-space point p along cell-space direction l would run inside a cell face:
// l parallel to the face's plane, p on it.
inline bool grazesFace(const glm::dvec3& p, const glm::dvec3& l)
{
    for (int a = 0; a < 3; ++a)
        if (l[a] == 0.0 && p[a] == std::floor(p[a])) return true;
    return false;
}

} // namespace brume
