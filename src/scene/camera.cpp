#include "brume/scene/camera.h"
#include "brume/core/error.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace brume {
namespace {
bool finite3(const glm::dvec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
}

void Camera::prepare()
{
    if (width < 1 || height < 1) throw ValueError("camera: resolution must be at least 1x1");
    if (!finite3(eye) || !finite3(lookAt) || !finite3(up)) throw ValueError("camera: eye, look_at and up must be finite");
    glm::dvec3 f = lookAt - eye;
    if (!(glm::length(f) > 0.0)) throw ValueError("camera: eye and look_at are the same point");
    mForward = glm::normalize(f);
    glm::dvec3 r = glm::cross(mForward, up);
    if (!(glm::length(r) > 1e-12 * glm::length(up)) || !(glm::length(up) > 0.0))
        throw ValueError("camera: up is zero or parallel to the view direction");
    mRight = glm::normalize(r);
    mUp = glm::cross(mRight, mForward);
    if (type == CameraType::Perspective) {
        if (!(fovDeg > 0.0 && fovDeg < 180.0)) throw ValueError("camera: fov must be in (0, 180) degrees, got " + std::to_string(fovDeg));
        mHalfWidth = std::tan(fovDeg * M_PI / 360.0);
    } else {
        if (!(orthoWidth > 0.0) || !std::isfinite(orthoWidth)) throw ValueError("camera: ortho_width must be positive");
        mHalfWidth = 0.5 * orthoWidth;
    }
}

void Camera::ray(double px, double py, glm::dvec3& o, glm::dvec3& d) const
{
    double sx = (2.0 * px / width - 1.0) * mHalfWidth;
    double sy = (1.0 - 2.0 * py / height) * mHalfWidth * double(height) / double(width);
    if (type == CameraType::Perspective) {
        o = eye;
        d = glm::normalize(mForward + sx * mRight + sy * mUp);
    } else {
        o = eye + sx * mRight + sy * mUp;
        d = mForward;
    }
}

int viewAxis(const glm::dvec3& lo, const glm::dvec3& hi)
{
    const glm::dvec3 size = hi - lo;
    int thin = size.x <= size.y ? 0 : 1;
    if (size.z <= size[thin]) return 2;
    const double next = std::min(size[1 - thin], size.z);
    return size[thin] < 0.5 * next ? thin : 2;
}

Camera frameBox(const glm::dvec3& lo, const glm::dvec3& hi, CameraType type, double fovDeg, int width, int height)
{
    Camera cam;
    cam.type = type;
    cam.fovDeg = fovDeg;
    cam.width = width;
    cam.height = height;
    // The view's right, up and back (towards the eye) as world axes: (x, y, z), (y, z, x) or (-x, z, y).
    const int axis = viewAxis(lo, hi);
    const int ri = axis == 2 ? 0 : axis == 0 ? 1 : 0, ui = axis == 2 ? 1 : 2;
    glm::dvec3 back(0.0), upAxis(0.0);
    back[axis] = 1.0;
    upAxis[ui] = 1.0;
    glm::dvec3 c = 0.5 * (lo + hi), h = 0.5 * (hi - lo);
    const glm::dvec3 half(h[ri], h[ui], h[axis]);  // in the view's frame
    double aspect = double(height) / double(width);
    cam.lookAt = c;
    cam.up = upAxis;
    const double margin = 1.05;
    if (type == CameraType::Perspective) {
        double th = std::tan(fovDeg * M_PI / 360.0), tv = th * aspect;
        // A corner (x, y, z) relative to the centre is in view when |x| <= th (dist - z) and |y| <= tv (dist - z).
        double dist = 0.0;
        for (int k = 0; k < 8; ++k) {
            glm::dvec3 p((k & 4) ? half.x : -half.x, (k & 2) ? half.y : -half.y, (k & 1) ? half.z : -half.z);
            dist = std::max(dist, p.z + margin * std::abs(p.x) / th);
            dist = std::max(dist, p.z + margin * std::abs(p.y) / tv);
        }
        dist = std::max(dist, half.z * 1.01 + 1e-9 * (1.0 + glm::length(c)));
        cam.eye = c + dist * back;
    } else {
        cam.orthoWidth = margin * 2.0 * std::max(half.x, half.y / aspect);
        if (!(cam.orthoWidth > 0.0)) cam.orthoWidth = 1.0;
        cam.eye = c + (2.0 * half.z + 0.1 * std::max({half.x, half.y, half.z})) * back;
    }
    return cam;
}

} // namespace brume
