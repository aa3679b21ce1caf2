// Pinhole perspective and orthographic cameras.
#pragma once
#include <glm/glm.hpp>

namespace brume {

enum class CameraType { Perspective, Orthographic };

struct Camera {
    CameraType type = CameraType::Perspective;
    glm::dvec3 eye{0, 0, 1}, lookAt{0, 0, 0}, up{0, 1, 0};
    double fovDeg = 40.0;     // horizontal field of view (perspective)
    double orthoWidth = 1.0;  // horizontal extent of the view in world units (orthographic)
    int width = 1280, height = 720;

    // Checks the values and derives the basis; throws ValueError naming the bad value.
    void prepare();
    // World-space ray through film position (px, py) in pixels, (0, 0) the top-left corner. d is unit length.
    void ray(double px, double py, glm::dvec3& o, glm::dvec3& d) const;
    // The unit view direction (after prepare()).
    const glm::dvec3& forward() const { return mForward; }
    // The film's basis and half width (tan(fov/2), or half the orthographic width), for the GPU's own rays.
    const glm::dvec3& right() const { return mRight; }
    const glm::dvec3& upVector() const { return mUp; }
    double halfWidth() const { return mHalfWidth; }

private:
    glm::dvec3 mForward{0, 0, -1}, mRight{1, 0, 0}, mUp{0, 1, 0};
    double mHalfWidth = 1.0;  // tan(fov/2) for perspective, orthoWidth/2 for orthographic
};

// The axis a box is seen along by default: z, unless the box is thin along x or y (under half its next
// smallest side: a single sagittal or coronal slice), which is then seen face on.
int viewAxis(const glm::dvec3& lo, const glm::dvec3& hi);

// The default view of a box: on the + side of its centre along viewAxis, looking at the centre (along -z
// with +y up; along -x with +z up; along -y with +z up), placed so that every corner of the box is inside
// the frame (with a 5% margin).
Camera frameBox(const glm::dvec3& lo, const glm::dvec3& hi, CameraType type, double fovDeg, int width, int height);

} // namespace brume
