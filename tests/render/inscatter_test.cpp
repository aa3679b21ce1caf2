// The closed forms behind single scattering (src/render/inscatter.h) against the integrals they stand for.
#include "inscatter.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace brume;

namespace {

// integral_0^A e^(-u) F(u) du by 64-point composite Simpson on 4096 panels: F smooth, error < 1e-14 here.
template <class F>
double numeric(F&& f, double A)
{
    const int n = 1 << 14;
    double h = A / n, s = 0;
    for (int i = 0; i <= n; ++i) {
        double u = i * h, w = (i == 0 || i == n) ? 1 : (i % 2 ? 4 : 2);
        s += w * std::exp(-u) * f(u);
    }
    return s * h / 3.0;
}

} // namespace

// An exponential source (the constant-density case) is integrated exactly, for optical depths from 1e-9
// to 60, sources rising or falling along the piece, and the degenerate x = A + ln(fa/fb) = 0.
TEST(Inscatter, ExponentialSourceIsExact)
{
    for (double A : {1e-9, 1e-4, 0.3, 1.0, 4.5, 60.0})
        for (double kappa : {-3.0, -1.0, -0.2, 0.0, 0.7, 5.0}) {
            const double fa = 0.37, fb = fa * std::exp(-kappa * A), Am = 0.41 * A, fm = fa * std::exp(-kappa * Am);
            const double got = pieceIntegral(fa, fm, fb, Am, A);
            const double beta = 1.0 + kappa;
            const double want = std::abs(beta * A) < 1e-12 ? fa * A : fa * -std::expm1(-beta * A) / beta;
            // closed form against closed form: a few rounding errors of the logs and exponentials
            EXPECT_NEAR(got, want, 1e-12 * std::abs(want)) << "A " << A << " kappa " << kappa;
        }
}

// ln F a parabola: the first-order term in e^w makes the error second order, at most about w^2 / 2 of the
// integral (w the parabola's largest distance from the line, w = |c| A^2 / 4); without it the error would
// be about w / 6 (for w = 1e-2: 1.7e-3, against the bound 5e-5).
TEST(Inscatter, ParabolicLogSourceIsSecondOrder)
{
    for (double A : {0.1, 1.0, 3.0})
        for (double w : {1e-3, 1e-2, -1e-2}) {
            const double fa = 2.0, kappa = 0.8, c = 4.0 * w / (A * A);
            auto F = [&](double u) { return fa * std::exp(-kappa * u + c * u * (u - A)); };
            const double Am = 0.5 * A;
            const double got = pieceIntegral(fa, F(Am), F(A), Am, A), want = numeric(F, A);
            EXPECT_LE(std::abs(got - want), 0.5 * w * w * want + 1e-14) << "A " << A << " w " << w;
        }
}

// Where the source is 0 at an end (behind the phase lobe, or fully shadowed) it is linear in u.
TEST(Inscatter, LinearSourceWhereItVanishes)
{
    for (double A : {1e-6, 0.5, 8.0}) {
        auto F = [&](double u) { return 3.0 * u / A; };
        EXPECT_NEAR(pieceIntegral(0.0, 0.0, 3.0, 0.0, A), numeric(F, A), 1e-12 * numeric(F, A) + 1e-18) << A;
        EXPECT_EQ(pieceIntegral(1.0, 1.0, 1.0, 0.5, 0.0), 0.0);  // no optical depth, no scattering
    }
}
