// Embree 3 behind Surfaces (render/surfaces.h): one device and one scene per Surfaces, one triangle
// geometry per mesh, robust and high-quality build (offline frames trace many rays per build).
#include "brume/render/surfaces.h"
#include "brume/core/error.h"
#include "brume/render/integrator.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>

namespace brume {

struct Surfaces::Embree {
    RTCDevice device = nullptr;
    RTCScene scene = nullptr;
    ~Embree()
    {
        if (scene) rtcReleaseScene(scene);
        if (device) rtcReleaseDevice(device);
    }
};

namespace {
void check(RTCDevice device, const char* what)
{
    const RTCError e = rtcGetDeviceError(device);
    if (e == RTC_ERROR_NONE) return;
    const char* why = e == RTC_ERROR_OUT_OF_MEMORY ? "out of memory" : e == RTC_ERROR_UNSUPPORTED_CPU ? "this CPU is not supported" : "internal error";
    throw IoError(std::string("Embree: ") + what + ": " + why + " (code " + std::to_string(int(e)) + ")");
}
} // namespace

Surfaces::Surfaces() : mEmbree(std::make_unique<Embree>())
{
    mEmbree->device = rtcNewDevice("verbose=0");
    if (!mEmbree->device) throw IoError("Embree: cannot create a device (code " + std::to_string(int(rtcGetDeviceError(nullptr))) + ")");
    mEmbree->scene = rtcNewScene(mEmbree->device);
    rtcSetSceneFlags(mEmbree->scene, RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(mEmbree->scene, RTC_BUILD_QUALITY_HIGH);
    check(mEmbree->device, "new scene");
}

Surfaces::~Surfaces() = default;

void Surfaces::add(const std::vector<glm::dvec3>& points, const std::vector<glm::uvec3>& triangles, int material, bool flat,
                   const std::string& name)
{
    Mesh m;
    m.points = points;
    m.triangles = triangles;
    m.material = material;
    for (const glm::uvec3& t : triangles)
        if (t.x >= points.size() || t.y >= points.size() || t.z >= points.size())
            throw ValueError(name + ": a triangle names a vertex the mesh does not have");
    const double inf = std::numeric_limits<double>::infinity();
    std::pair<glm::dvec3, glm::dvec3> box{glm::dvec3(inf), glm::dvec3(-inf)};
    for (const glm::dvec3& p : points) {
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) throw ValueError(name + ": a vertex is NaN or infinite");
        box.first = glm::min(box.first, p);
        box.second = glm::max(box.second, p);
    }
    lo = glm::min(lo, box.first);
    hi = glm::max(hi, box.second);
    mBoxes.push_back(box);
    if (!flat) {
        m.normals.assign(points.size(), glm::dvec3(0.0));
        for (const glm::uvec3& t : triangles) {
            const glm::dvec3 n = glm::cross(points[t.y] - points[t.x], points[t.z] - points[t.x]);  // length: twice the area
            m.normals[t.x] += n;
            m.normals[t.y] += n;
            m.normals[t.z] += n;
        }
    }
    RTCGeometry g = rtcNewGeometry(mEmbree->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), points.size()));
    auto* ix = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), triangles.size()));
    check(mEmbree->device, "mesh buffers");
    for (size_t i = 0; i < points.size(); ++i)
        for (int k = 0; k < 3; ++k) v[3 * i + size_t(k)] = float(points[i][k]);
    for (size_t i = 0; i < triangles.size(); ++i)
        for (int k = 0; k < 3; ++k) ix[3 * i + size_t(k)] = triangles[i][k];
    rtcCommitGeometry(g);
    rtcAttachGeometryByID(mEmbree->scene, g, unsigned(mMeshes.size()));
    rtcReleaseGeometry(g);
    check(mEmbree->device, "mesh");
    mTriangles += triangles.size();
    mMeshes.push_back(std::move(m));
    mNames.push_back(name);
}

void Surfaces::commit()
{
    if (!mMeshes.empty()) epsilon = 1e-5 * std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z, std::abs(lo.x), std::abs(lo.y), std::abs(lo.z),
                                                     std::abs(hi.x), std::abs(hi.y), std::abs(hi.z), 1e-300});
    rtcCommitScene(mEmbree->scene);
    check(mEmbree->device, "scene build");
}

MeshHit Surfaces::intersect(const glm::dvec3& o, const glm::dvec3& d, double tmin, double tmax) const
{
    MeshHit hit;
    if (mMeshes.empty()) return hit;
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRayHit rh;
    rh.ray.org_x = float(o.x), rh.ray.org_y = float(o.y), rh.ray.org_z = float(o.z);
    rh.ray.dir_x = float(d.x), rh.ray.dir_y = float(d.y), rh.ray.dir_z = float(d.z);
    rh.ray.tnear = float(tmin);
    rh.ray.tfar = std::isfinite(tmax) ? float(tmax) : std::numeric_limits<float>::infinity();
    rh.ray.mask = ~0u;
    rh.ray.flags = 0;
    rh.ray.time = 0.f;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(mEmbree->scene, &ctx, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return hit;
    const Mesh& m = mMeshes[rh.hit.geomID];
    const glm::uvec3& tri = m.triangles[rh.hit.primID];
    const glm::dvec3 &a = m.points[tri.x], &b = m.points[tri.y], &c = m.points[tri.z];
    glm::dvec3 ng = glm::cross(b - a, c - a);
    const double dn = glm::dot(d, ng);
    // The distance to the triangle's plane in double (Embree's float t is good to about 1e-7 relative).
    hit.t = dn != 0.0 ? glm::dot(a - o, ng) / dn : double(rh.ray.tfar);
    if (!(hit.t > tmin) || !(hit.t < tmax)) hit.t = double(rh.ray.tfar);
    ng = glm::normalize(ng);
    if (dn > 0.0) ng = -ng;
    hit.geometric = ng;
    hit.normal = ng;
    if (!m.normals.empty()) {
        const double u = rh.hit.u, v = rh.hit.v;
        glm::dvec3 n = (1.0 - u - v) * m.normals[tri.x] + u * m.normals[tri.y] + v * m.normals[tri.z];
        const double len = glm::length(n);
        if (len > 0.0) {
            n /= len;
            hit.normal = glm::dot(n, ng) < 0.0 ? -n : n;  // the side the ray sees
        }
    }
    hit.material = m.material;
    return hit;
}

bool Surfaces::mayBlock(const glm::dvec3& lo, const glm::dvec3& hi, const glm::dvec3& toLight) const
{
    // Some p in [lo, hi] and t >= 0 with p + t toLight in a mesh box M, if and only if the centre's ray
    // meets M grown by the half size (plus the shadow rays' offset, so that touching counts).
    const glm::dvec3 c = 0.5 * (lo + hi), h = 0.5 * (hi - lo) + epsilon;
    for (const auto& [mlo, mhi] : mBoxes) {
        double t0 = 0.0, t1 = std::numeric_limits<double>::infinity();
        if (clipToBox(c, toLight, mlo - h, mhi + h, t0, t1)) return true;
    }
    return false;
}

bool Surfaces::occluded(const glm::dvec3& o, const glm::dvec3& d, double tmin, double tmax) const
{
    if (mMeshes.empty()) return false;
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRay ray;
    ray.org_x = float(o.x), ray.org_y = float(o.y), ray.org_z = float(o.z);
    ray.dir_x = float(d.x), ray.dir_y = float(d.y), ray.dir_z = float(d.z);
    ray.tnear = float(tmin);
    ray.tfar = std::isfinite(tmax) ? float(tmax) : std::numeric_limits<float>::infinity();
    ray.mask = ~0u;
    ray.flags = 0;
    ray.time = 0.f;
    rtcOccluded1(mEmbree->scene, &ctx, &ray);
    return ray.tfar < 0.f;  // Embree sets tfar to -inf on a hit
}

} // namespace brume
