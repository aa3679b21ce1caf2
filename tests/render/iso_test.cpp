// Isosurfaces against closed forms and brute force: a linear field's plane, the Marschner-Lobb signal
// against a fine search on the same trilinear field (with rays along cell faces and edges), an isovalue
// exactly at a voxel, the nearest filter's faces, and node skipping.
#include "brume/io/image.h"
#include "brume/render/iso.h"
#include "brume/render/integrator.h"
#include "brume/render/renderer.h"
#include "brume/volume/builder.h"
#include "scenes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>

using namespace brume;
using namespace brume::test;

namespace {


// Brute force on the same field: the trilinear value at o + t d in steps of h, the first sign change of
// f - V, then bisection to 1e-13.
bool bruteHit(const Volume& vol, double V, const glm::dvec3& o, const glm::dvec3& d, double tmax, double h, double& t)
{
    auto f = [&](double s) {
        const glm::dvec3 q(vol.indexFromWorld * glm::dvec4(o + s * d, 1.0));
        return densityAtCell(vol.tree, Filter::Trilinear, q) - V;
    };
    double a = 0.0, fa = f(0.0);
    for (double b = h; b <= tmax; b += h) {
        const double fb = f(b);
        if (fa == 0.0) { t = a; return true; }
        if ((fa < 0.0) != (fb < 0.0)) {
            double lo = a, hi = b;
            for (int i = 0; i < 200 && hi - lo > 1e-13; ++i) {
                const double m = 0.5 * (lo + hi);
                ((f(m) < 0.0) == (fa < 0.0) ? lo : hi) = m;
            }
            t = 0.5 * (lo + hi);
            return true;
        }
        a = b;
        fa = fb;
    }
    return false;
}

// Marschner and Lobb (1994): f_M = 6, alpha = 0.25, on [-1, 1]^3, values in [0, 1].
double marschnerLobb(double x, double y, double z)
{
    const double pi = 3.14159265358979323846, fM = 6.0, alpha = 0.25;
    const double r = std::sqrt(x * x + y * y);
    const double rho = std::cos(2.0 * pi * fM * std::cos(pi * r / 2.0));
    return (1.0 - std::sin(pi * z / 2.0) + alpha * (1.0 + rho)) / (2.0 * (1.0 + alpha));
}

// f = 0.1 + 0.04 z over voxels x, y in [0, 10), z in [0, 20): trilinear interpolation reproduces it inside,
// and it falls linearly to 0 over the cells past either end.
Volume rampAlongZ()
{
    GridBuilder b(1.0);
    for (int x = 0; x < 10; ++x)
        for (int y = 0; y < 10; ++y)
            for (int z = 0; z < 20; ++z) b.setVoxel({x, y, z}, float(0.1 + 0.04 * z));
    return b.build();
}

// rampAlongZ's field along a ray parallel to z away from the grid's sides, and the optical depth of a
// transfer function over [z0, z1] of it by a 2e5-step midpoint rule (error ~1e-10: kappa is piecewise
// linear in z with a few kinks).
double rampValue(double z)
{
    if (z <= -1.0 || z >= 20.0) return 0.0;
    if (z < 0.0) return 0.1 * (z + 1.0);    // from 0 at z = -1 to the first voxel
    if (z > 19.0) return 0.86 * (20.0 - z);  // from the last voxel to 0 at z = 20
    return 0.1 + 0.04 * z;
}
double depthAlongZ(const TransferFunction& tf, double z0, double z1)
{
    const int n = 200000;
    double sum = 0;
    for (int i = 0; i < n; ++i) sum += tf.extinction(rampValue(z0 + (i + 0.5) * (z1 - z0) / n));
    return sum * (z1 - z0) / n;
}

} // namespace

// f = 0.3 + 0.02 x + 0.01 y + 0.015 z is reproduced exactly by trilinear interpolation, so the surface
// f = 0.5 is the plane 0.02 x + 0.01 y + 0.015 z = 0.2: every hit lies on it to 1e-6 (the ray's
// distance to the analytic plane), for rays from all sides, and the normal is the plane's.
TEST(Isosurface, LinearFieldGivesTheAnalyticPlane)
{
    GridBuilder b(1.0);
    for (int x = 0; x < 24; ++x)
        for (int y = 0; y < 24; ++y)
            for (int z = 0; z < 24; ++z) b.setVoxel({x, y, z}, float(0.3 + 0.02 * x + 0.01 * y + 0.015 * z));
    Volume vol = b.build();
    const glm::dvec3 a(0.02, 0.01, 0.015);
    Random rnd(7);
    int hits = 0;
    for (int i = 0; i < 400; ++i) {
        // From inside, where f < 0.5: the first crossing is the plane's (the faces of the box, where the
        // field falls to 0, are crossed downwards only from there).
        const glm::dvec3 o(1 + 3 * rnd(), 1 + 3 * rnd(), 1 + 3 * rnd());
        const glm::dvec3 d = glm::normalize(glm::dvec3(rnd(), rnd(), rnd()) + 0.05);
        IsoHit h;
        TraversalCounters c;
        if (!firstIsoHit(vol, Filter::Trilinear, 0.5, o, d, h, c)) continue;
        const glm::dvec3 x = o + h.t * d;
        if (x.x < 1 || x.y < 1 || x.z < 1 || x.x > 22 || x.y > 22 || x.z > 22) continue;  // inside the field
        ++hits;
        EXPECT_NEAR(glm::dot(a, x), 0.2, 1e-6 * glm::length(a)) << i;
        EXPECT_NEAR(std::abs(glm::dot(h.normal, glm::normalize(a))), 1.0, 1e-9) << i;
        EXPECT_LE(glm::dot(h.normal, d), 0.0);  // facing the ray
    }
    EXPECT_GT(hits, 100);
}

// The Marschner-Lobb signal sampled 41^3 on [-1, 1]^3 at isovalue 0.5: every first hit equals a brute-force
// search on the same trilinear field (steps of 1e-3 voxels, then bisection) within 1e-6; also for rays
// that run along cell faces and along cell edges. Where a ray grazes the surface, two roots may lie closer
// than the search's step, which then misses both: there the exact hit must come first and be confirmed by
// a search 1000 times finer around it (at most 3 such rays of 153).
TEST(Isosurface, MarschnerLobbMatchesABruteForceRootSearch)
{
    const int n = 41;
    const double h = 2.0 / (n - 1);
    GridBuilder b(h);
    glm::dmat4 xf(1.0);
    xf[0][0] = xf[1][1] = xf[2][2] = h;
    xf[3] = glm::dvec4(-1.0, -1.0, -1.0, 1.0);
    b.setTransform(xf);
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j)
            for (int k = 0; k < n; ++k) b.setVoxel({i, j, k}, float(marschnerLobb(-1 + i * h, -1 + j * h, -1 + k * h)));
    Volume vol = b.build();
    Random rnd(3);
    std::vector<std::pair<glm::dvec3, glm::dvec3>> rays;
    for (int i = 0; i < 150; ++i) {
        glm::dvec3 d = glm::normalize(glm::dvec3(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5));
        rays.push_back({glm::dvec3(0.8 * (rnd() - 0.5), 0.8 * (rnd() - 0.5), 0.8 * (rnd() - 0.5)) - 3.0 * d, d});
    }
    // Along a cell face (y on a voxel plane) and along a cell edge (x and y on voxel planes).
    rays.push_back({glm::dvec3(-1.5, -1 + 17 * h, 0.13), glm::normalize(glm::dvec3(1, 0, 0.2))});
    rays.push_back({glm::dvec3(-1 + 22 * h, -1 + 9 * h, -1.5), glm::dvec3(0, 0, 1)});
    rays.push_back({glm::dvec3(-1 + 20 * h, -1.5, -1 + 20 * h), glm::dvec3(0, 1, 0)});
    int hits = 0, grazing = 0;
    for (size_t i = 0; i < rays.size(); ++i) {
        const auto& [o, d] = rays[i];
        IsoHit hit;
        TraversalCounters c;
        const bool exact = firstIsoHit(vol, Filter::Trilinear, 0.5, o, d, hit, c);
        double t = 0;
        const bool brute = bruteHit(vol, 0.5, o, d, 6.0, 1e-3 * h, t);
        ASSERT_EQ(exact, brute) << i;
        if (!exact) continue;
        ++hits;
        if (std::abs(hit.t - t) <= 1e-6) continue;
        // The steps missed a pair of roots closer than a step (a ray grazing the surface): the exact hit
        // must come first and be found by a search 1000 times finer around it.
        ++grazing;
        EXPECT_LT(hit.t, t) << i;
        double fine = 0;
        ASSERT_TRUE(bruteHit(vol, 0.5, o + (hit.t - 2e-3 * h) * d, d, 4e-3 * h, 1e-6 * h, fine)) << i;
        EXPECT_NEAR(hit.t, hit.t - 2e-3 * h + fine, 1e-6) << i;
    }
    EXPECT_LE(grazing, 3);
    EXPECT_GT(hits, 100);
}

// An isovalue that a voxel holds exactly, on a ray through that voxel's centre along an axis where the
// value rises through it: the hit is at the voxel, to rounding; at the range's ends (the largest value,
// reached at one voxel only) the ray that passes through it hits there.
TEST(Isosurface, IsovalueExactlyAtAVoxelAndAtTheRangeEnds)
{
    GridBuilder b(1.0);
    for (int x = 0; x < 5; ++x)
        for (int y = 0; y < 5; ++y)
            for (int z = 0; z < 9; ++z) b.setVoxel({x, y, z}, float(0.125 * (z + 1) + (x == 2 && y == 2 && z == 8 ? 0.5 : 0.0)));
    Volume vol = b.build();
    IsoHit h;
    TraversalCounters c;
    // 0.125 (z + 1) = 0.5 at z = 3: from z = -2 along +z through x = y = 1.
    ASSERT_TRUE(firstIsoHit(vol, Filter::Trilinear, 0.5, glm::dvec3(1, 1, -2), glm::dvec3(0, 0, 1), h, c));
    EXPECT_NEAR(h.t, 5.0, 1e-12);
    // The largest value 1.625 only at voxel (2, 2, 8).
    ASSERT_TRUE(firstIsoHit(vol, Filter::Trilinear, 1.625, glm::dvec3(2, 2, -2), glm::dvec3(0, 0, 1), h, c));
    EXPECT_NEAR(h.t, 10.0, 1e-12);
    EXPECT_FALSE(firstIsoHit(vol, Filter::Trilinear, 1.625, glm::dvec3(1, 1, -2), glm::dvec3(0, 0, 1), h, c));
}

// Nearest: each voxel a cube, so a box of value 1 over z = 0..19 has its surface at the face z = -0.5,
// with the face's normal; the ray leaving the box through z = 19.5 crosses it again (a semi-opaque
// surface sees both).
TEST(Isosurface, NearestFilterHitsTheVoxelFaces)
{
    Volume box = zBox(0, 19, 1.0f);
    std::vector<double> ts;
    std::vector<glm::dvec3> normals;
    TraversalCounters c;
    const glm::dvec3 d = glm::normalize(glm::dvec3(0.1, 0.05, 1.0));
    isoCrossings(box, Filter::Nearest, {0.5}, glm::dvec3(4.2, 4.3, -5), d, [&](const IsoHit& h) {
        ts.push_back(h.t);
        normals.push_back(h.normal);
        return true;
    }, c);
    ASSERT_EQ(ts.size(), 2u);
    EXPECT_NEAR(-5 + ts[0] * d.z, -0.5, 1e-12);
    EXPECT_NEAR(-5 + ts[1] * d.z, 19.5, 1e-12);
    EXPECT_NEAR(normals[0].z, -1.0, 1e-12);
    EXPECT_NEAR(normals[1].z, -1.0, 1e-12);  // facing the ray on the way out too
}

// Skipping: a grid of value 0.2 everywhere but a small bump to 0.9; the walk for the isovalue 0.5 enters
// only the nodes around the bump, far fewer cells than a walk that visits everything (the average
// projection), and the frame shows the bump.
TEST(Isosurface, NodesWhoseRangeHoldsNoIsovalueArePassedOver)
{
    GridBuilder b(1.0);
    for (int x = 0; x < 64; ++x)
        for (int y = 0; y < 64; ++y)
            for (int z = 0; z < 64; ++z) {
                const double r2 = (x - 40) * (x - 40) + (y - 40) * (y - 40) + (z - 40) * (z - 40);
                b.setVoxel({x, y, z}, float(0.2 + 0.7 * std::exp(-r2 / 8.0)));
            }
    Volume vol = b.build();
    TraversalCounters iso, all;
    double sumT = 0;
    int hits = 0;
    for (int i = 0; i < 64; ++i)
        for (int j = 0; j < 64; ++j) {
            const glm::dvec3 o(i + 0.5, j + 0.5, -10), d(0, 0, 1);
            IsoHit h;
            if (firstIsoHit(vol, Filter::Trilinear, 0.5, o, d, h, iso)) {
                ++hits;
                sumT += h.t;
            }
            double v;
            projectAlong(vol, Filter::Trilinear, Blend::Average, o, d, v, all);
        }
    EXPECT_GT(hits, 10);
    EXPECT_LT(hits, 200);
    EXPECT_LT(5 * iso.cells, all.cells) << iso.cells << " " << all.cells;
}

// The plan: --iso makes an Isosurface frame, shaded; a plane facing the headlight shows
// C (ka + kd) + ks where the field's gradient points at the camera (closed form of shadeSurface).
TEST(Isosurface, FrameShadesAPlaneFacingTheHeadlight)
{
    Volume vol = rampAlongZ();
    MediumDesc m;
    IsoSurface s;
    s.value = 0.5;
    s.color = {0.6, 0.4, 0.2};
    m.isosurfaces.push_back(s);
    IntegratorDesc integ;
    RenderPlan plan = makePlan(LoadedScene::single(&vol, m, {}, integ));
    ASSERT_EQ(plan.kernel, RayKernel::Isosurface);
    RenderStats st;
    const Image img = renderFrame(orthoAlongZ(), plan, FilmDesc{}, {1, false}, st);
    const DvrShading& sh = plan.shading;
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(img.pixel(0, 0)[c], s.color[c] * (sh.ambient + sh.diffuse) + sh.specular, 1e-6) << c;
    EXPECT_NEAR(img.pixel(0, 0)[3], 1.0, 1e-6);
}

// Two surfaces facing the headlight, the nearer at opacity 0.4: the pixel is 0.4 of the first's shade plus
// 0.6 of the second's (front to back), alpha 1 (the second is opaque). The ramp rises along +z and the
// camera looks along +z, so 0.3 (z = 5) is met before 0.5 (z = 10). Float pixels: 1e-6.
TEST(Isosurface, SemiOpaqueSurfacesCompositeFrontToBack)
{
    Volume vol = rampAlongZ();
    MediumDesc m;
    IsoSurface a, b;
    a.value = 0.3;
    a.color = {0.6, 0.4, 0.2};
    a.opacity = 0.4;
    b.value = 0.5;
    b.color = {0.1, 0.3, 0.9};
    m.isosurfaces = {a, b};
    const RenderPlan plan = makePlan(LoadedScene::single(&vol, m, {}, IntegratorDesc{}));
    ASSERT_EQ(plan.kernel, RayKernel::Isosurface);
    RenderStats st;
    const Image img = renderFrame(orthoAlongZ(), plan, FilmDesc{}, {1, false}, st);
    const DvrShading& sh = plan.shading;
    for (int c = 0; c < 3; ++c) {
        const double first = a.color[c] * (sh.ambient + sh.diffuse) + sh.specular, second = b.color[c] * (sh.ambient + sh.diffuse) + sh.specular;
        EXPECT_NEAR(img.pixel(0, 0)[c], 0.4 * first + 0.6 * second, 1e-6) << c;
    }
    EXPECT_NEAR(img.pixel(0, 0)[3], 1.0, 1e-6);
}

// A level set renders as its zero surface: OpenVDB's sphere of radius 6 at voxel 0.5, stored as
// (half-width - distance), hit at the value levelSetZero. Trilinear interpolation of the distance |x| - r
// is off by at most h^2 / 8 times the sum of its second derivatives' bounds, 2 / r over the cell, and the
// cells that hold the surface reach r >= R - sqrt(3) h: every hit lies within h^2 / (4 (R - sqrt(3) h))
// of the sphere (0.0122; the gradient's magnitude is 1).
TEST(Isosurface, LevelSetSphereHitsLieWithinItsInterpolationError)
{
    const double R = 6.0, h = 0.5;
    GridBuilder b;
    b.makeLevelSetSphere(R, h);
    Volume vol = b.build();
    ASSERT_GT(vol.levelSetZero, 0.0);
    Random rnd(5);
    double worst = 0;
    for (int i = 0; i < 300; ++i) {
        const glm::dvec3 d = glm::normalize(glm::dvec3(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5));
        const glm::dvec3 aim(2 * (rnd() - 0.5), 2 * (rnd() - 0.5), 2 * (rnd() - 0.5));
        IsoHit hit;
        TraversalCounters c;
        ASSERT_TRUE(firstIsoHit(vol, Filter::Trilinear, vol.levelSetZero, aim - 20.0 * d, d, hit, c)) << i;
        worst = std::max(worst, std::abs(glm::length(aim - 20.0 * d + hit.t * d) - R));
    }
    EXPECT_LT(worst, h * h / (4 * (R - std::sqrt(3.0) * h)));
    EXPECT_GT(worst, 1e-5);  // the bound is about interpolation, which is not exact here
}

// The surface layers read back from the EXR with the names compositors expect: a plane z = 10 (the field
// 0.1 + 0.04 z at 0.5) seen by an orthographic camera along +z from z = -20: depth.Z is 30, N faces the
// camera (0, 0, -1), P lies on the plane under the pixel; and where no surface is, depth is infinite.
TEST(Isosurface, DepthNormalAndPositionLayersReadBack)
{
    Volume vol = rampAlongZ();
    MediumDesc m;
    m.isosurfaces.push_back(IsoSurface{});
    m.isosurfaces[0].value = 0.5;
    Camera cam;
    cam.type = CameraType::Orthographic;
    cam.eye = {4.3, 4.6, -20};
    cam.lookAt = {4.3, 4.6, 0};
    cam.orthoWidth = 16;  // wider than the grid: the outer pixels see nothing
    cam.width = cam.height = 8;
    cam.prepare();
    FilmDesc film;
    film.aovs = {"depth", "normal", "position"};
    RenderStats st;
    const Image img = renderFrame(cam, LoadedScene::single(&vol, m, {}, IntegratorDesc{}), film, {1, false}, st);
    const std::string path = ::testing::TempDir() + "/brume_aov.exr";
    writeImage(path, img);
    const Image back = readExr(path);
    std::map<std::string, const std::vector<float>*> ch;
    for (const ImageChannel& c : back.channels) ch[c.name] = &c.values;
    for (const char* n : {"depth.Z", "N.X", "N.Y", "N.Z", "P.X", "P.Y", "P.Z"}) ASSERT_TRUE(ch.count(n)) << n;
    int seen = 0, empty = 0;
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x) {
            const size_t i = size_t(y) * 8 + size_t(x);
            glm::dvec3 o, d;
            cam.ray(x + 0.5, y + 0.5, o, d);
            const bool inside = o.x > 0.5 && o.x < 8.5 && o.y > 0.5 && o.y < 8.5;  // away from the grid's sides
            if (!std::isfinite((*ch["depth.Z"])[i])) {
                ++empty;
                EXPECT_EQ(back.pixel(x, y)[3], 0.f);
                continue;
            }
            if (!inside) continue;
            ++seen;
            EXPECT_NEAR((*ch["depth.Z"])[i], 30.0, 1e-5);
            EXPECT_NEAR((*ch["N.Z"])[i], -1.0, 1e-6);
            EXPECT_NEAR((*ch["P.Z"])[i], 10.0, 1e-5);
            EXPECT_NEAR((*ch["P.X"])[i], o.x, 1e-5);
        }
    EXPECT_GT(seen, 10);
    EXPECT_GT(empty, 10);
    std::remove(path.c_str());
}

// Exact shadow rays: a floor (voxels z = 0..3) under a cube (z = 10..13), the nearest filter's faces, the
// camera looking straight down, a directional light travelling along (0.6, 0, -0.8). The floor's top face
// (z = 3.5, normal +z) is lit, C (ka + kd 0.8) + ks |N.H|^n, except where the cube stands between it and
// the light: there only the ambient term, C ka, is left (closed forms, float pixels 1e-6). A light along
// the view would put the shadow under the cube, where the camera cannot see it: the displaced light shows it.
TEST(Isosurface, ExactShadowRaysDarkenWhatOtherSurfacesHide)
{
    GridBuilder b(1.0);
    for (int x = 0; x < 48; ++x)
        for (int y = 0; y < 24; ++y)
            for (int z = 0; z <= 3; ++z) b.setVoxel({x, y, z}, 1.f);
    for (int x = 10; x <= 17; ++x)
        for (int y = 8; y <= 15; ++y)
            for (int z = 10; z <= 13; ++z) b.setVoxel({x, y, z}, 1.f);
    Volume vol = b.build();
    MediumDesc m;
    IsoSurface s;
    s.value = 0.5;
    s.color = {0.5, 0.6, 0.7};
    m.isosurfaces.push_back(s);
    LightDesc sun;
    sun.direction = glm::normalize(glm::dvec3(0.6, 0, -0.8));
    IntegratorDesc integ;
    integ.filter = Filter::Nearest;
    Camera cam;
    cam.type = CameraType::Orthographic;
    cam.eye = {23.5, 11.5, 40};
    cam.lookAt = {23.5, 11.5, 0};
    cam.orthoWidth = 48;
    cam.width = 48;
    cam.height = 24;
    cam.prepare();
    RenderPlan plan = makePlan(LoadedScene::single(&vol, m, {sun}, integ));
    RenderStats st;
    const Image img = renderFrame(cam, plan, FilmDesc{}, {1, false}, st);
    EXPECT_GT(st.shadowRays, 0u);
    const DvrShading& sh = plan.shading;
    const glm::dvec3 n(0, 0, 1), toLight = -sun.direction, h = glm::normalize(toLight + glm::dvec3(0, 0, 1));
    const glm::dvec3 litColour = s.color * (sh.ambient + sh.diffuse * glm::dot(n, toLight)) + glm::dvec3(sh.specular * std::pow(glm::dot(n, h), sh.shininess));
    const glm::dvec3 shadowed = s.color * sh.ambient;
    // Pixel x covers world x in [x - 0.5, x + 0.5) (pixel centres at x); image rows run from +y down.
    // The floor's top at z = 3.5 is in the cube's shadow where the ray to the light passes the cube:
    // from (x, y, 3.5) along (-0.6, 0, 0.8) the cube's slab z = 9.5..13.5 is reached at x - 4.5 .. x - 7.5.
    auto at = [&](int x, int y) { return glm::dvec3(img.pixel(x, 23 - y)[0], img.pixel(x, 23 - y)[1], img.pixel(x, 23 - y)[2]); };
    for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(at(40, 3)[c], litColour[c], 1e-6) << c;    // open floor
        EXPECT_NEAR(at(21, 11)[c], shadowed[c], 1e-6) << c;    // x - 4.5 .. x - 7.5 = 16.5 .. 13.5: under the cube's shadow
        EXPECT_NEAR(at(30, 11)[c], litColour[c], 1e-6) << c;   // 25.5 .. 22.5: past the cube
    }
}

// The stepped search, for comparison: on a linear field the secant between two samples is the plane itself
// (to the float voxels' rounding, 3e-8 of the value over a slope of 0.04 per voxel: 1e-6); across a bump thinner than a step, crossed twice between two samples, it sees nothing where the
// exact search hits.
TEST(Isosurface, SteppedSearchIsExactOnALineAndMissesWhatFallsBetweenSamples)
{
    GridBuilder b(1.0);
    for (int x = 0; x < 6; ++x)
        for (int y = 0; y < 6; ++y)
            for (int z = 0; z < 20; ++z) b.setVoxel({x, y, z}, float(0.1 + 0.04 * z + (z == 4 ? 0.5 : 0.0)));
    Volume vol = b.build();
    const glm::dvec3 o(2.3, 2.6, -3), d(0, 0, 1);
    std::vector<double> hits;
    TraversalCounters c;
    isoCrossingsStepped(vol, {0.5}, o, d, 2.0, 0.25, [&](const IsoHit& h) { hits.push_back(h.t); return true; }, c);
    // The bump at z = 4 (values 0.26, 0.76, 0.34 at z = 3, 4, 5) crosses 0.5 twice between z = 3.5 and 5.5
    // (the samples at t = 0.5 + 2k, z = -2.5 + 2k), which both lie below 0.5: only the plane z = 10 is seen.
    ASSERT_FALSE(hits.empty());
    EXPECT_NEAR(-3 + hits[0], 10.0, 1e-6);
    IsoHit exact;
    ASSERT_TRUE(firstIsoHit(vol, Filter::Trilinear, 0.5, o, d, exact, c));
    EXPECT_LT(-3 + exact.t, 4.0);  // the bump's near side
}

// A semi-opaque isosurface inside a transfer function's volume: along +z through f = 0.1 + 0.04 z (exact
// under trilinear interpolation inside, falling to 0 over the cells past either end), the ray is cut at
// f = 0.51, at z1 = 10.25 on the way in and again at z2 = 20 - 0.51 / 0.86 where the field falls to 0 past
// the last voxel, and each crossing composited there:
//   L = C (1 - T1) + T1 (a Cs + (1 - a) (C (1 - T2) + T2 (a Cs + (1 - a) C (1 - T3)))),
// T1, T2, T3 the transmittances between the crossings (each the integral of kappa(f(z)) by a 2e5-step
// midpoint rule on the analytic f: error ~1e-10), Cs the shaded colour facing the headlight (both
// crossings' gradients point along z), C (ka + kd) + ks. Float pixels: 1e-6.
TEST(Isosurface, SemiOpaqueSurfaceInsideATransferFunctionComposites)
{
    Volume vol = rampAlongZ();
    const char* spec = "0:0.2,0.5,0.9,0;0.2:0.2,0.5,0.9,0;0.25:0.2,0.5,0.9,0.08;1:0.2,0.5,0.9,0.08";
    MediumDesc m = withTf(spec);
    IsoSurface s;
    s.value = 0.51;
    s.color = {0.9, 0.7, 0.3};
    s.opacity = 0.4;
    m.isosurfaces.push_back(s);
    IntegratorDesc integ;
    integ.threshold = 0.0;
    RenderPlan plan = makePlan(LoadedScene::single(&vol, m, {}, integ));
    ASSERT_EQ(plan.kernel, RayKernel::Layered);
    RenderStats st;
    const Image img = renderFrame(orthoAlongZ(), plan, FilmDesc{}, {1, false}, st);
    const TransferFunction tf = parseTransferFunction(spec, "test");
    auto depth = [&](double z0, double z1) { return depthAlongZ(tf, z0, z1); };
    const double z1 = 10.25, z2 = 20.0 - 0.51 / 0.86;
    const double T1 = std::exp(-depth(-1.0, z1)), T2 = std::exp(-depth(z1, z2)), T3 = std::exp(-depth(z2, 20.0)), a = s.opacity;
    const DvrShading& sh = plan.shading;
    const glm::dvec3 C(0.2, 0.5, 0.9), Cs = s.color * (sh.ambient + sh.diffuse) + glm::dvec3(sh.specular);
    const glm::dvec3 want = C * (1 - T1) + T1 * (a * Cs + (1 - a) * (C * (1 - T2) + T2 * (a * Cs + (1 - a) * C * (1 - T3))));
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(img.pixel(0, 0)[c], want[c], 1e-6) << c;
    EXPECT_NEAR(img.pixel(0, 0)[3], 1 - T1 * (1 - a) * T2 * (1 - a) * T3, 1e-6);
    EXPECT_GT(T1, 0.3);  // light from behind the surface counts
    EXPECT_LT(T2, 0.8);
    integ.backToFront = true;  // the other order: the surfaces are pieces like any other
    const Image back = renderFrame(orthoAlongZ(), LoadedScene::single(&vol, m, {}, integ), FilmDesc{}, {1, false}, st);
    for (int c = 0; c < 4; ++c) EXPECT_NEAR(back.pixel(0, 0)[c], img.pixel(0, 0)[c], 1e-6) << c;
}

// The same surface lit by a directional light from behind and aside, (0.3, 0, -1) normalised: the light
// reaching the first crossing has passed the volume from z = 20 down to z1 (the depth along z over the
// cosine) and the second surface (times 1 - a): exact shadow rays through the volume and the surfaces.
// The light shades the first crossing C (ka + kd |N.L| Tl) + ks |N.H|^n Tl; what lies behind it is the
// unlit volume, as above (1e-6).
TEST(Isosurface, SurfaceInsideAVolumeIsShadowedByTheVolumeAndTheOtherSurfaces)
{
    Volume vol = rampAlongZ();
    const char* spec = "0:0.2,0.5,0.9,0;0.2:0.2,0.5,0.9,0;0.25:0.2,0.5,0.9,0.08;1:0.2,0.5,0.9,0.08";
    MediumDesc m = withTf(spec);
    IsoSurface s;
    s.value = 0.51;
    s.color = {0.9, 0.7, 0.3};
    s.opacity = 0.4;
    m.isosurfaces.push_back(s);
    LightDesc sun;
    sun.direction = glm::normalize(glm::dvec3(0.3, 0, -1));
    IntegratorDesc integ;
    integ.threshold = 0.0;
    RenderPlan plan = makePlan(LoadedScene::single(&vol, m, {sun}, integ));
    RenderStats st;
    const Image img = renderFrame(orthoAlongZ(), plan, FilmDesc{}, {1, false}, st);
    const TransferFunction tf = parseTransferFunction(spec, "test");
    auto depth = [&](double z0, double z1) { return depthAlongZ(tf, z0, z1); };
    const double z1 = 10.25, z2 = 20.0 - 0.51 / 0.86, a = s.opacity;
    const double T1 = std::exp(-depth(-1.0, z1)), T2 = std::exp(-depth(z1, z2)), T3 = std::exp(-depth(z2, 20.0));
    const glm::dvec3 toLight = -sun.direction, d(0, 0, 1), n(0, 0, -1);
    const double cosine = toLight.z;
    // To the light from the first crossing: the rest of the volume along the slanted path, and the second
    // surface; from the second crossing: what lies past it.
    const double light1 = std::exp(-depth(z1, 20.0) / cosine) * (1 - a), light2 = std::exp(-depth(z2, 20.0) / cosine);
    const DvrShading& sh = plan.shading;
    const glm::dvec3 h = glm::normalize(toLight - d);
    auto shaded = [&](double light) {
        return s.color * (sh.ambient + sh.diffuse * std::abs(glm::dot(n, toLight)) * light) +
               glm::dvec3(sh.specular * std::pow(std::abs(glm::dot(n, h)), sh.shininess) * light);
    };
    const glm::dvec3 C(0.2, 0.5, 0.9);
    const glm::dvec3 want = C * (1 - T1) + T1 * (a * shaded(light1) + (1 - a) * (C * (1 - T2) + T2 * (a * shaded(light2) + (1 - a) * C * (1 - T3))));
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(img.pixel(0, 0)[c], want[c], 1e-6) << c;
    EXPECT_GT(st.shadowRays, 0u);
    EXPECT_LT(light1, 0.5);  // the shadow matters
}

// A slice plane inside a render: the box of density 0.5 over z = 0..19 (sigma_a 0.1), the plane z = 10
// grey (0.5 over the largest value 0.5: white), seen along +z. Opaque: the pixel is T1 white with T1 the
// transmittance to the plane, exp(-0.1 (0.25 + 5)) (the entry ramp cell holds a quarter, 10 voxels at 0.5
// five), alpha 1. At opacity 0.5: half of that, and alpha 1 - T1 0.5 T2, T2 = exp(-0.1 (4.5 + 0.25)) for
// the rest of the box. Closed forms, float pixels 1e-6.
TEST(SlicePlane, DrawnInsideARenderComposites)
{
    Volume box = zBox(0, 19, 0.5f);
    MediumDesc m;
    m.sigmaA = glm::dvec3(0.1);
    m.coefficientsGiven = true;
    IntegratorDesc integ;
    integ.threshold = 0.0;
    for (double opacity : {1.0, 0.5}) {
        LoadedScene scene = LoadedScene::single(&box, m, {}, integ);
        SlicePlaneDesc p;
        p.point = {0, 0, 10};
        p.normal = {0, 0, 2};
        p.opacity = opacity;
        scene.slicePlane = p;
        RenderPlan plan = makePlan(scene);
        ASSERT_EQ(plan.kernel, RayKernel::Layered);
        RenderStats st;
        const Image img = renderFrame(orthoAlongZ(), plan, FilmDesc{}, {1, false}, st);
        const double T1 = std::exp(-0.1 * (0.25 + 5.0)), T2 = std::exp(-0.1 * (4.5 + 0.25));
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(img.pixel(0, 0)[c], opacity * T1, 1e-6) << opacity;
        EXPECT_NEAR(img.pixel(0, 0)[3], 1.0 - T1 * (1.0 - opacity) * T2, 1e-6) << opacity;
    }
}

// Without a transfer function the plane's grey is the value over the grid's largest: the box of 0.5 with one
// voxel of 1 in a corner far from the ray (its cells do not reach it) is drawn at grey 0.5, behind the
// same T1 as above (closed form, float pixels 1e-6).
TEST(SlicePlane, GreyIsTheValueOverTheGridsLargest)
{
    GridBuilder b(1.0);
    b.fillBox({0, 0, 0}, {9, 9, 19}, 0.5f);
    b.setVoxel({0, 0, 15}, 1.0f);
    Volume box = b.build();
    MediumDesc m;
    m.sigmaA = glm::dvec3(0.1);
    m.coefficientsGiven = true;
    IntegratorDesc integ;
    integ.threshold = 0.0;
    LoadedScene scene = LoadedScene::single(&box, m, {}, integ);
    SlicePlaneDesc p;
    p.point = {0, 0, 10};
    p.normal = {0, 0, 1};
    scene.slicePlane = p;
    RenderStats st;
    const Image img = renderFrame(orthoAlongZ(), makePlan(scene), FilmDesc{}, {1, false}, st);
    const double T1 = std::exp(-0.1 * (0.25 + 5.0));
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(img.pixel(0, 0)[c], 0.5 * T1, 1e-6) << c;
    EXPECT_NEAR(img.pixel(0, 0)[3], 1.0, 1e-6);
}

