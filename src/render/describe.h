// Private to src/render: small helpers for the plan's and the providers' descriptions.
#pragma once
#include <glm/glm.hpp>

#include <cstdio>
#include <string>

namespace brume {

inline bool positive(const glm::dvec3& v) { return v.x > 0.0 || v.y > 0.0 || v.z > 0.0; }

// "r,g,b" with %g.
inline std::string rgb(const glm::dvec3& v)
{
    char buf[96];
    std::snprintf(buf, sizeof buf, "%g,%g,%g", v.x, v.y, v.z);
    return buf;
}

} // namespace brume
