// Meshes in a scene (render/surfaces.h) against closed forms: a plane cutting a constant box ends the
// volume's integral exactly, surfaces are lit and shadowed, and surfaces shadow the volume.
#include "brume/render/renderer.h"
#include "brume/render/surfaces.h"
#include "scenes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

using namespace brume;
using namespace brume::test;

namespace {

// A quad spanning [-100, 100] in x and y on the plane z = z0 + ax x + ay y.
void addPlane(Surfaces& s, double z0, double ax, double ay, int material)
{
    std::vector<glm::dvec3> p;
    for (glm::dvec2 c : {glm::dvec2(-100, -100), glm::dvec2(100, -100), glm::dvec2(100, 100), glm::dvec2(-100, 100)})
        p.push_back({c.x, c.y, z0 + ax * c.x + ay * c.y});
    s.add(p, {{0, 1, 2}, {0, 2, 3}}, material, true, "plane");
}

// One quad p0 p1 p2 p3 (flat, material 0) as a committed scene.
std::shared_ptr<Surfaces> quadScene(const glm::dvec3& p0, const glm::dvec3& p1, const glm::dvec3& p2, const glm::dvec3& p3)
{
    auto s = std::make_shared<Surfaces>();
    s->materials.push_back(SurfaceMaterial{});
    s->add({p0, p1, p2, p3}, {{0, 1, 2}, {0, 2, 3}}, 0, true, "quad");
    s->commit();
    return s;
}

std::shared_ptr<Surfaces> planeScene(double z0, double ax, double ay, const SurfaceMaterial& m)
{
    auto s = std::make_shared<Surfaces>();
    s->materials.push_back(m);
    addPlane(*s, z0, ax, ay, 0);
    s->commit();
    return s;
}

} // namespace

// A holdout plane z = 10.3 + 0.7 x + 0.2 y inside a box of density 1 (z from -0.5): the pixel's alpha is
// what the volume in front of the plane absorbs, 1 - exp(-sigma d) with d = z(x, y) + 0.5, and its
// colour is 0. With the trilinear filter the box's density ramps from 0 to 1 over [-1, 0], whose integral
// is that of the nearest filter's [-0.5, 0]: the same d. 1e-6: alpha is stored in float (6e-8 relative)
// and the hit's distance is recomputed in double on the plane.
TEST(Surfaces, HoldoutPlaneCutsAConstantBoxExactly)
{
    const Volume box = [] {
        GridBuilder b(1.0);
        b.fillBox({0, 0, 0}, {9, 9, 39}, 1.0f);
        return b.build();
    }();
    for (Filter f : {Filter::Nearest, Filter::Trilinear}) {
        MediumDesc m;
        m.sigmaA = glm::dvec3(0.05);
        IntegratorDesc integ;
        integ.filter = f;
        integ.threshold = 0.0;
        LoadedScene scene = LoadedScene::single(&box, m, {}, integ);
        SurfaceMaterial holdout;
        holdout.holdout = true;
        scene.surfaces = planeScene(10.3, 0.7, 0.2, holdout);
        const Camera cam = orthoAlongZ();
        RenderStats stats;
        const Image img = renderFrame(cam, scene, FilmDesc{}, {1, false}, stats);
        for (int y = 0; y < 2; ++y)
            for (int x = 0; x < 2; ++x) {
                glm::dvec3 o, d;
                cam.ray(x + 0.5, y + 0.5, o, d);
                const double depth = 10.3 + 0.7 * o.x + 0.2 * o.y + 0.5;
                EXPECT_NEAR(img.pixel(x, y)[3], -std::expm1(-0.05 * depth), 1e-6) << x << "," << y;
                EXPECT_EQ(img.pixel(x, y)[0], 0.f);
            }
    }
}

// An opaque plane under a constant environment C, no lights: the pixel is T color C (a Lambertian
// surface under a uniform sky reflects albedo times its radiance), alpha 1, and the transmittance AOV is
// the volume's exp(-sigma d).
TEST(Surfaces, OpaquePlaneBehindAVolumeUnderASky)
{
    const Volume box = [] {
        GridBuilder b(1.0);
        b.fillBox({0, 0, 0}, {9, 9, 39}, 1.0f);
        return b.build();
    }();
    MediumDesc m;
    m.sigmaA = glm::dvec3(0.05, 0.1, 0.2);
    IntegratorDesc integ;
    integ.filter = Filter::Nearest;
    integ.threshold = 0.0;
    LightDesc sky;
    sky.type = LightDesc::Type::Environment;
    sky.color = {0.5, 0.6, 0.7};
    LoadedScene scene = LoadedScene::single(&box, m, {sky}, integ);
    SurfaceMaterial mat;
    mat.color = {0.9, 0.5, 0.25};
    scene.surfaces = planeScene(12.0, 0.0, 0.0, mat);
    FilmDesc film;
    film.aovs = {"transmittance", "direct", "albedo"};
    RenderStats stats;
    const Image img = renderFrame(orthoAlongZ(), scene, film, {1, false}, stats);
    ASSERT_EQ(img.channels.size(), 9u);
    EXPECT_EQ(img.channels[0].name, "transmittance.R");
    for (int c = 0; c < 3; ++c) {
        const double T = std::exp(-m.sigmaA[c] * 12.5);
        EXPECT_NEAR(img.pixel(1, 1)[c], T * mat.color[c] * sky.color[c], 1e-6) << c;
        EXPECT_NEAR(img.channels[size_t(c)].values[3], T, 1e-6) << c;
        EXPECT_NEAR(img.channels[3 + size_t(c)].values[3], T * mat.color[c] * sky.color[c], 1e-6) << c;  // direct
        EXPECT_NEAR(img.channels[6 + size_t(c)].values[3], T * mat.color[c], 1e-6) << c;  // albedo: the medium's is 0
    }
    EXPECT_EQ(img.pixel(1, 1)[3], 1.f);
}

// A plane lit by a directional light at 60 degrees from its normal, with specular: E cos(60) (color / pi
// + s (n + 8) / (8 pi) (n.h)^n); a second plane between it and the light leaves only the sky.
TEST(Surfaces, DiffuseAndSpecularLightAndShadow)
{
    const double kPi = 3.14159265358979323846;
    SurfaceMaterial mat;
    mat.color = glm::dvec3(0.6);
    mat.specular = 0.5;
    mat.shininess = 20;
    const glm::dvec3 toLight = glm::normalize(glm::dvec3(std::sqrt(3.0), 0, -1));  // 60 degrees from -z
    LightDesc sun;
    sun.direction = -toLight;
    sun.intensity = 3.0;
    IntegratorDesc integ;
    Camera cam = orthoAlongZ();  // looks along +z: the plane's normal faces it (-z)
    for (bool blocked : {false, true}) {
        LoadedScene scene;
        scene.lights = {sun};
        scene.integrator = integ;
        auto s = std::make_shared<Surfaces>();
        s->materials.push_back(mat);
        addPlane(*s, 5.0, 0.0, 0.0, 0);
        if (blocked) {
            // A square 2 units towards the light from the view's centre (x in [4.53, 7.53], z = 4): it shadows the
            // hit points at x = 3.8 and hides only those at x = 4.8 from the camera.
            const glm::dvec3 c = glm::dvec3(4.3, 4.6, 5.0) + 2.0 * toLight;
            s->add({c + glm::dvec3(-1.5, -1.5, 0), c + glm::dvec3(1.5, -1.5, 0), c + glm::dvec3(1.5, 1.5, 0), c + glm::dvec3(-1.5, 1.5, 0)},
                   {{0, 1, 2}, {0, 2, 3}}, 0, true, "blocker");
        }
        s->commit();
        scene.surfaces = s;
        RenderStats stats;
        const Image img = renderFrame(cam, scene, FilmDesc{}, {1, false}, stats);
        const glm::dvec3 n(0, 0, -1), v(0, 0, -1);
        const glm::dvec3 h = glm::normalize(toLight + v);
        const double cosL = glm::dot(n, toLight);
        const double expected = blocked ? 0.0
                                        : 3.0 * cosL * (0.6 / kPi + 0.5 * 28.0 / (8.0 * kPi) * std::pow(glm::dot(n, h), 20.0));
        // The pixels whose rays pass beside the blocker (x = 3.8): their hit points' light crosses it.
        for (int y = 0; y < 2; ++y)
            for (int x = 0; x < 2; ++x) {
                glm::dvec3 o, d;
                cam.ray(x + 0.5, y + 0.5, o, d);
                if (o.x > 4.3) continue;
                for (int c = 0; c < 3; ++c) EXPECT_NEAR(img.pixel(x, y)[c], expected, 1e-6 * std::max(1.0, expected)) << blocked;
            }
    }
}

// A wall x = 7 beside a scattering box (x in [-0.5, 9.5]), the light coming along -x: the wall blocks the
// light of the points with y < 4.6 and is parallel to the camera's rays (along +z), so it hides nothing
// from the camera. The in-scattering of the pixels it shadows is exactly 0; the others' is unchanged
// (bit for bit: their shadow rays miss it), with exact shadow rays and with the transmittance cache
// (whose lookups the wall overrides).
TEST(Surfaces, SurfacesShadowTheVolume)
{
    const Volume box = zBox(0, 19, 1.0f);
    MediumDesc m;
    m.sigmaA = glm::dvec3(0.02);
    m.sigmaS = glm::dvec3(0.08);
    LightDesc sun;
    sun.direction = {-1, 0, 0};
    sun.intensity = 2.0;
    const Camera cam = orthoAlongZ();
    for (bool cache : {false, true}) {
        IntegratorDesc integ;
        integ.shadowCache = cache;
        LoadedScene scene = LoadedScene::single(&box, m, {sun}, integ);
        RenderStats st0, st1;
        // The same wall far below (y < -50) shadows nothing: the reference takes the same path.
        auto wallBelow = [](double top) { return quadScene({7, -100, -100}, {7, top, -100}, {7, top, 100}, {7, -100, 100}); };
        scene.surfaces = wallBelow(-50);
        const Image open = renderFrame(cam, scene, FilmDesc{}, {1, false}, st0);
        scene.surfaces = wallBelow(4.6);
        const Image shaded = renderFrame(cam, scene, FilmDesc{}, {1, false}, st1);
        for (int y = 0; y < 2; ++y)
            for (int x = 0; x < 2; ++x) {
                glm::dvec3 o, d;
                cam.ray(x + 0.5, y + 0.5, o, d);
                ASSERT_GT(open.pixel(x, y)[0], 0.01f);
                if (o.y < 4.6) EXPECT_EQ(shaded.pixel(x, y)[0], 0.f) << cache;
                else EXPECT_EQ(shaded.pixel(x, y)[0], open.pixel(x, y)[0]) << cache;
                EXPECT_EQ(shaded.pixel(x, y)[3], open.pixel(x, y)[3]);  // the same transmittance
            }
    }
}

// A mesh that no leaf's light can reach (below a volume lit from above and the side) leaves a cached frame
// bit for bit as it is without the mesh: its leaves keep the cached cells, their shadows need no occlusion
// ray. With an oblique light, where the cached cells and the general path differ in their last digits.
TEST(Surfaces, MeshesOutOfTheLightsWayCostTheCacheNothing)
{
    const Volume box = zBox(0, 19, 1.0f);
    MediumDesc m;
    m.sigmaA = glm::dvec3(0.05);
    m.sigmaS = glm::dvec3(0.2);
    LightDesc sun;
    sun.direction = glm::normalize(glm::dvec3(-1, -0.3, -0.2));
    IntegratorDesc integ;
    integ.shadowCache = true;
    LoadedScene scene = LoadedScene::single(&box, m, {sun}, integ);
    RenderStats bare, with;
    const Image a = renderFrame(orthoAlongZ(), scene, FilmDesc{}, {1, false}, bare);
    scene.surfaces = quadScene({-100, -50, -100}, {100, -50, -100}, {100, -50, 100}, {-100, -50, 100});
    const Image b = renderFrame(orthoAlongZ(), scene, FilmDesc{}, {1, false}, with);
    EXPECT_EQ(a.rgba, b.rgba);
    EXPECT_EQ(bare.cacheLookups, with.cacheLookups);
    EXPECT_EQ(bare.shadowRays, with.shadowRays);
}
