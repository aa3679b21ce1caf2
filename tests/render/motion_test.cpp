// Motion blur (render/motion.h) against the box filter it should be: a box moving at a constant velocity,
// and a camera moving past a still box, blur its edge into the shutter's average.
#include "brume/core/error.h"
#include "brume/render/motion.h"
#include "brume/render/renderer.h"
#include "scenes.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

using namespace brume;
using namespace brume::test;

namespace {

// 16 x 1 pixels, orthographic, looking along +z across x in [16, 24] at y = 4.6.
Camera edgeCamera(double dx = 0.0)
{
    Camera cam;
    cam.type = CameraType::Orthographic;
    cam.eye = {20 + dx, 4.6, -20};
    cam.lookAt = {20 + dx, 4.6, 0};
    cam.orthoWidth = 8;
    cam.width = 16;
    cam.height = 1;
    cam.prepare();
    return cam;
}

Volume boxOf(const Coord& lo, const Coord& hi, float v)
{
    GridBuilder b(1.0);
    if (v != 0.f) b.fillBox(lo, hi, v);
    return b.build();
}

// The shutter open over the first second (frames at 1 fps), 32 times a pixel.
MotionBlurDesc oneSecond()
{
    MotionBlurDesc mb;
    mb.open = 0.0;
    mb.close = 1.0;
    mb.fps = 1.0;
    mb.samples = 32;
    return mb;
}

// The moving box's plan: extinction 0.1 per unit value, moved by `vel` over one second (oneSecond), marched
// at 0.25 voxels with the nearest filter and no early stop.
RenderPlan movingPlan(const Volume& box, const VelocityGrid& vel)
{
    MediumDesc m;
    m.sigmaA = glm::dvec3(0.1);
    m.velocityGrid = "vel";
    IntegratorDesc integ;
    integ.type = IntegratorType::March;
    integ.filter = Filter::Nearest;
    integ.step = 0.25;
    integ.threshold = 0.0;
    LoadedScene scene = LoadedScene::single(&box, m, {}, integ);
    scene.volumes[0].velocity = &vel;
    scene.motionBlur = oneSecond();
    return makePlan(scene);
}

// The shutter's average transmittance at pixel x of a box whose right face (x = 19.5 at dt = 0) moves to
// 19.5 + 4 dt for dt in [0, 1]: inside for the share f of the shutter, T_in there, 1 elsewhere.
double predicted(double x, double Tin)
{
    const double f = std::clamp(1.0 - (x - 19.5) / 4.0, 0.0, 1.0);
    return 1.0 - f + f * Tin;
}

} // namespace

// N times stratified over the shutter with one shift per pixel: the count of samples that see the box
// differs from N f by less than 1, so the estimate is within (1 - T_in) / N of the average (exactly, not
// only in expectation), plus float rounding.
TEST(MotionBlur, ConstantVelocityBlursAnEdgeAsABoxFilter)
{
    const Volume box = boxOf({0, 0, 0}, {19, 9, 9}, 1.0f);
    // v = (4, 0, 0) world units a second over a region that holds every moved sample point.
    const Volume vx = boxOf({-40, -20, -20}, {70, 30, 30}, 4.0f), zero = boxOf({0, 0, 0}, {0, 0, 0}, 0.f);
    VelocityGrid vel;
    vel.part[0] = &vx;
    for (int k = 1; k < 6; ++k) vel.part[k] = &zero;
    EXPECT_DOUBLE_EQ(vel.maxSpeed(), 4.0);
    const MotionBlurDesc mb = oneSecond();
    const RenderPlan plan = movingPlan(box, vel);
    ASSERT_EQ(plan.kernel, RayKernel::MotionMarch);
    const Camera cam = edgeCamera();
    RenderStats stats;
    const Image img = renderFrame(cam, plan, FilmDesc{}, {1, false}, stats);
    // T inside the box: a pixel left of every position of the edge.
    double Tin = -1, xin = 1e9;
    for (int x = 0; x < 16; ++x) {
        glm::dvec3 o, d;
        cam.ray(x + 0.5, 0.5, o, d);
        if (o.x < xin) {
            xin = o.x;
            Tin = 1.0 - img.pixel(x, 0)[3];
        }
    }
    ASSERT_LT(xin, 19.5);
    EXPECT_NEAR(Tin, std::exp(-0.1 * 10.0), 0.1 * 0.25 * 1.0);  // the march: at most one step's depth off
    int blurred = 0;
    for (int x = 0; x < 16; ++x) {
        glm::dvec3 o, d;
        cam.ray(x + 0.5, 0.5, o, d);
        const double T = 1.0 - img.pixel(x, 0)[3];
        EXPECT_NEAR(T, predicted(o.x, Tin), (1.0 - Tin) / mb.samples + 1e-6) << "x = " << o.x;
        blurred += o.x > 19.5 && o.x < 23.5;
    }
    EXPECT_GE(blurred, 6);  // pixels on the moving edge, not only inside or outside
}

// The same edge from a camera moving the other way past a still box (exact integrator: T_in is
// exp(-sigma 10) to rounding), the camera placed by RenderOptions::cameraAt at each sample's time.
TEST(MotionBlur, MovingCameraBlursAStillEdge)
{
    const Volume box = boxOf({0, 0, 0}, {19, 9, 9}, 1.0f);
    MediumDesc m;
    m.sigmaA = glm::dvec3(0.1);
    IntegratorDesc integ;
    integ.filter = Filter::Nearest;
    integ.threshold = 0.0;
    LoadedScene scene = LoadedScene::single(&box, m, {}, integ);
    const MotionBlurDesc mb = oneSecond();
    scene.motionBlur = mb;
    const RenderPlan plan = makePlan(scene);
    EXPECT_EQ(plan.kernel, RayKernel::ClosedForm);
    RenderOptions opts{1, false};
    opts.cameraAt = [](double tf) { return edgeCamera(-4.0 * tf); };
    const Camera cam = edgeCamera();
    RenderStats stats;
    const Image img = renderFrame(cam, plan, FilmDesc{}, opts, stats);
    const double Tin = std::exp(-1.0);
    for (int x = 0; x < 16; ++x) {
        glm::dvec3 o, d;
        cam.ray(x + 0.5, 0.5, o, d);
        EXPECT_NEAR(1.0 - img.pixel(x, 0)[3], predicted(o.x, Tin), (1.0 - Tin) / mb.samples + 1e-6) << "x = " << o.x;
    }
    // Without the shutter the edge is sharp.
    LoadedScene still = scene;
    still.motionBlur.reset();
    const Image sharp = renderFrame(cam, still, FilmDesc{}, {1, false}, stats);
    for (int x = 0; x < 16; ++x) {
        glm::dvec3 o, d;
        cam.ray(x + 0.5, 0.5, o, d);
        EXPECT_NEAR(1.0 - sharp.pixel(x, 0)[3], o.x < 19.5 ? Tin : 1.0, 1e-6);
    }
}

TEST(MotionBlur, RefusesWhatItDoesNotBlur)
{
    const Volume box = boxOf({0, 0, 0}, {3, 3, 3}, 1.0f);
    MediumDesc m;
    m.sigmaS = glm::dvec3(0.5);
    LightDesc sun;
    IntegratorDesc integ;
    integ.bounces = 2;
    LoadedScene scene = LoadedScene::single(&box, m, {sun}, integ);
    scene.motionBlur = MotionBlurDesc{};
    EXPECT_THROW(makePlan(scene), UsageError);
    scene.integrator.bounces = 0;
    scene.integrator.blend = Blend::Maximum;
    EXPECT_THROW(makePlan(scene), UsageError);
    // A velocity grid named but not loaded.
    scene.integrator.blend = Blend::Composite;
    scene.volumes[0].medium.velocityGrid = "vel";
    EXPECT_THROW(makePlan(scene), UsageError);
}

// A box of extinction 0.1 (voxels 0 .. 19 along one axis, 0 .. 9 along the others: world [-0.5, 19.5) and
// [-0.5, 9.5) with the nearest filter) moving at 4 world units a second towards -x, then -y, then -z
// (each from the velocity grid's negative part), over a one-second shutter at 1 fps. At time dt the
// volume's value at x is its stored value at x - v dt, so the box lies over [-0.5 - 4 dt, 19.5 - 4 dt):
// a pixel at c along that axis sees it for the share f(c) of the shutter where c is inside, and its
// transmittance averages to 1 - f + f T_in, T_in = exp(-0.1 * 10) across the 10 voxels the ray crosses (the
// march's 40 samples of 0.25 cover them exactly). 32 strata with one shift per pixel count a share within
// 1/32 of f: within (1 - T_in) / 32 (plus float rounding). Moved the wrong way, the box would cover
// [-0.5 + 4 dt, ...): pixels left of it would be clear and those right of 19.5 blurred.
TEST(MotionBlur, MovesTheBoxAgainstNegativeVelocitiesPerAxis)
{
    const Volume speed = boxOf({-40, -40, -40}, {70, 70, 70}, 4.0f), zero = boxOf({0, 0, 0}, {0, 0, 0}, 0.f);
    const MotionBlurDesc mb = oneSecond();
    const double Tin = std::exp(-1.0);
    for (int axis = 0; axis < 3; ++axis) {
        Coord hi{9, 9, 9};
        hi[axis] = 19;
        const Volume box = boxOf({0, 0, 0}, hi, 1.0f);
        VelocityGrid vel;
        for (int k = 0; k < 6; ++k) vel.part[k] = &zero;
        vel.part[3 + axis] = &speed;  // v = -4 along the axis
        EXPECT_NEAR(vel.at(glm::dvec3(5.0))[axis], -4.0, 1e-6);  // v = part[k] - part[k + 3]
        const RenderPlan plan = movingPlan(box, vel);
        ASSERT_EQ(plan.kernel, RayKernel::MotionMarch);
        // A row of 28 pixels along the axis, centred at 8.25 (no pixel centre on a face), looking across the
        // box through its middle: along +z for x and y, along +x for z.
        Camera cam;
        cam.type = CameraType::Orthographic;
        glm::dvec3 centre(4.6, 4.6, 4.6);
        centre[axis] = 8.25;
        const glm::dvec3 view = axis == 2 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 0, 1);
        cam.eye = centre - 30.0 * view;
        cam.lookAt = centre;
        cam.up = axis == 1 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
        cam.orthoWidth = 28;
        cam.width = 28;
        cam.height = 1;
        cam.prepare();
        RenderStats stats;
        const Image img = renderFrame(cam, plan, FilmDesc{}, {1, false}, stats);
        int blurred = 0;
        for (int x = 0; x < cam.width; ++x) {
            glm::dvec3 o, d;
            cam.ray(x + 0.5, 0.5, o, d);
            ASSERT_NEAR(std::abs(cam.right()[axis]), 1.0, 1e-12);
            const double c = o[axis];
            const double f = std::max(0.0, std::min(1.0, (19.5 - c) / 4.0) - std::max(0.0, (-0.5 - c) / 4.0));
            const double T = 1.0 - img.pixel(x, 0)[3];
            EXPECT_NEAR(T, 1.0 - f + f * Tin, (1.0 - Tin) / mb.samples + 1e-6) << "axis " << axis << " at " << c;
            blurred += f > 0.0 && f < 1.0;
        }
        EXPECT_GE(blurred, 8) << "pixels on both moving faces (four each)";
    }
}
