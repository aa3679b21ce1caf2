#version 430
// The GPU raycaster: one invocation per pixel walks the flat tree (flat_layout.h, the CPU's own layout) by a
// hierarchical DDA that skips what the CPU walk skips (ranges with the trilinear halo), reads leaf values
// from a 3D texture atlas of 9^3 bricks (a leaf and its +1 apron, brick i at the i-th place of the atlas) and
// integrates emission-absorption front to back, stopping on the CPU's threshold (docs/gpu.md).
// Specialised by defines set by the host (src/gpu/raycaster.cpp), so a frame runs only what it uses:
//   TRILINEAR          dual cells and halo ranges (else voxel cells and plain ranges)
//   HARDWARE_FETCH     the texture unit's trilinear filter (else eight texelFetch and the lerp in the shader)
//   MARCH              a jittered fixed-step march (else the closed form per cell: exact)
//   EMISSION           the medium emits (else only transmittance is computed)
//   TRANSFER           the optics come from a transfer function (MARCH only), read from a buffer
//   LIGHTS             single scattering from directional lights through their transmittance lattices
//                      (MARCH only)
//   SHADOW_BUILD       the other entry: one invocation per lattice point writes the density integral from
//                      it to the light (the same walk, accumulating instead of compositing)
//   PROJECTION         the largest (blendMode 0), smallest (1) or average (2) value along the ray, exact
//                      (src/render/mip.cpp), then mapped to a pixel by the transfer function or grey
//   PROBE              a test's entry: the tree's values and ranges at given voxels, as the walk reads them
// glslangValidator compiles this file as it is (tests/gpu/shaders_test.sh); the host replaces the two lines
// below with flat_layout.h's text, the walk's include with raycast_walk.glsl's, and adds the defines after
// #version.
#extension GL_GOOGLE_include_directive : require
#include "brume/volume/flat_layout.h"

layout(local_size_x = 8, local_size_y = 8) in;

// The flat tree's header, root entries, upper and lower nodes (not the leaves), read as words at the
// layout's word offsets (flat_layout.h).
layout(std430, binding = 0) readonly buffer Tree { uint tw[]; };
layout(binding = 0) uniform sampler3D atlas;
layout(rgba32f, binding = 0) writeonly uniform image2D outImage;

uniform ivec2 resolution;
uniform int bricksX, bricksY;   // bricks per row and per layer of the atlas
uniform vec3 atlasTexels;       // the atlas's size in texels
uniform bool perspective;
uniform vec3 eye, forward, right, up;
uniform float halfWidth, aspect;  // tan(fov/2) or the orthographic half width; height / width
uniform mat4 indexFromWorld;
uniform float cellShift;        // 0.5 for nearest (cell i is voxel i), 0 for trilinear
uniform vec3 boxLo, boxHi;      // cell space: every cell that holds density
uniform float threshold;
uniform vec3 sigmaT, emissionRGB;  // per unit value per world unit
uniform vec4 background;        // straight colour and alpha
uniform vec3 environment;
uniform float stepVoxels;       // MARCH: the step in cells
uniform uvec2 seed;             // MARCH: the jitter's seed (low, high 32 bits)
#ifdef TRANSFER
// Control points as (value, r, g, b, opacity), values increasing.
layout(std430, binding = 4) readonly buffer Transfer { float tfData[]; };
uniform int tfCount;
uniform float tfUnitDistance;   // 0: opacity is extinction
#endif
#ifdef LIGHTS
// Per directional light: the unit direction to it, its radiance, and its lattice of density integrals (every
// `latticeStride`-th voxel from latticeLo, index space), read with the frame's filter.
uniform int lightCount;
uniform vec3 lightToLight[4], lightRadiance[4];
uniform vec3 sigmaS;
uniform float phaseG;
// Four samplers, not an array: Mesa 22's llvmpipe reads the atlas as zeros when a sampler array follows it.
layout(binding = 1) uniform sampler3D shadowLattice0;
layout(binding = 2) uniform sampler3D shadowLattice1;
layout(binding = 3) uniform sampler3D shadowLattice2;
layout(binding = 4) uniform sampler3D shadowLattice3;
uniform vec3 latticeLo, latticeDims;
uniform float latticeStride;
uniform vec3 lightGradient[4];  // nearest, stride 1: minus d(path length to the light) / d(index point)
#endif
#ifdef SHADOW_BUILD
layout(r32f, binding = 1) writeonly uniform image3D latticeOut;
uniform vec3 latticeLo, toLight;
uniform ivec3 latticeSize;
uniform float latticeStride, stopAt;
uniform mat4 worldFromIndex;
float sumD = 0.0;
#endif
#ifdef PROJECTION
uniform int blendMode;
uniform float ceiling;      // the grid's largest value: a maximum that reaches it is final
uniform float greyScale;    // without a transfer function: L = value * greyScale, opaque
float best = 0.0, sumValue = 0.0, sumLength = 0.0;
bool anyData = false;
void take(float v)
{
    best = !anyData ? v : blendMode == 0 ? max(best, v) : min(best, v);
    anyData = true;
}
bool projectionGoesOn() { return blendMode != 0 || best < ceiling; }
#endif
float kInf = uintBitsToFloat(0x7f800000u);  // (not const: GLSL 4.3 folds no bit casts)


// ---------------------------------------------------------------------------------------------------------
// The tree's fields.
uint rootCount() { return tw[BRUME_HEADER_ROOT_COUNT]; }
uint rootWord(uint e) { return rootEntryWord(sectionWord(tw[BRUME_HEADER_ROOT_OFFSET]), e); }
ivec3 wordsCoord(uint w) { return ivec3(int(tw[w]), int(tw[w + 1u]), int(tw[w + 2u])); }
Range wordsRange(uint w) { return Range(uintBitsToFloat(tw[w]), uintBitsToFloat(tw[w + 1u])); }
ivec3 rootOrigin(uint e) { return wordsCoord(rootOriginWord(rootWord(e))); }
uint rootChild(uint e) { return tw[rootChildWord(rootWord(e))]; }
float rootTile(uint e) { return uintBitsToFloat(tw[rootTileWord(rootWord(e))]); }
Range rootRange(uint e, bool halo) { return wordsRange(rootRangeWord(rootWord(e), halo)); }
// Node n of the upper or lower section: its first word.
uint upperWord(uint n) { return nodeWord(sectionWord(tw[BRUME_HEADER_UPPER_OFFSET]), uint(BRUME_UPPER_SLOTS), n); }
uint lowerWord(uint n) { return nodeWord(sectionWord(tw[BRUME_HEADER_LOWER_OFFSET]), uint(BRUME_LOWER_SLOTS), n); }
uint nodeChild(uint w, uint slots, int s) { return tw[nodeChildWord(w, slots, uint(s))]; }
float nodeTile(uint w, uint slots, int s) { return uintBitsToFloat(tw[nodeTileWord(w, slots, uint(s))]); }
Range nodeRange(uint w, uint slots, int s, bool halo) { return wordsRange(nodeRangeWord(w, slots, uint(s), halo)); }
ivec3 nodeContent(uint w, bool hi, bool halo) { return wordsCoord(nodeContentWord(w, hi, halo)); }

// ---------------------------------------------------------------------------------------------------------
// The jitter: splitmix64 of (seed, x, y) as src/render/renderer.cpp's pixelJitter, in 32-bit halves.
uvec2 add64(uvec2 a, uvec2 b)
{
    uint carry;
    uint lo = uaddCarry(a.x, b.x, carry);
    return uvec2(lo, a.y + b.y + carry);
}
uvec2 mul64(uvec2 a, uvec2 b)
{
    uint hi, lo;
    umulExtended(a.x, b.x, hi, lo);
    return uvec2(lo, hi + a.x * b.y + a.y * b.x);
}
uvec2 xorShift64(uvec2 z, int s)  // z ^ (z >> s), 0 < s < 32
{
    return z ^ uvec2((z.x >> s) | (z.y << (32 - s)), z.y >> s);
}
float pixelJitter(uvec2 px)
{
    uvec2 z = add64(add64(mul64(seed, uvec2(0x7F4A7C15u, 0x9E3779B9u)), uvec2(px.x, px.y)), uvec2(0xD9B4E019u, 0x632BE59Bu));
    z = mul64(xorShift64(z, 30), uvec2(0x1CE4E5B9u, 0xBF58476Du));
    z = mul64(xorShift64(z, 27), uvec2(0x133111EBu, 0x94D049BBu));
    z = xorShift64(z, 31);
    return float(z.y >> 8) * (1.0 / 16777216.0);  // the top 24 of the 53 bits the CPU keeps
}

// ---------------------------------------------------------------------------------------------------------
// Values: the atlas and the tree's tiles.
ivec3 brickBase(uint leaf)
{
    int i = int(leaf);
    return ivec3(i % bricksX, (i / bricksX) % bricksY, i / (bricksX * bricksY)) * 9;
}

// Index of the root entry holding cell c, or -1.
int rootAt(ivec3 c)
{
    // No return inside the loop: Mesa 22's llvmpipe got every call after an invocation's first wrong so.
    int found = -1;
    for (uint i = 0u; i < rootCount(); ++i) {
        ivec3 o = rootOrigin(i);
        if (found < 0 && all(greaterThanEqual(c, o)) && all(lessThan(c, o + 4096))) found = int(i);
    }
    return found;
}

int upperSlot(ivec3 c) { ivec3 s = (c >> 7) & 31; return (s.x << 10) | (s.y << 5) | s.z; }
int lowerSlot(ivec3 c) { ivec3 s = (c >> 3) & 15; return (s.x << 8) | (s.y << 4) | s.z; }

// The value of voxel c (0 outside every node), as DensityTree::valueAt.
float valueAt(ivec3 c)
{
    int r = rootAt(c);
    if (r < 0) return 0.0;
    uint u = rootChild(uint(r));
    if (u == BRUME_NO_CHILD) return rootTile(uint(r));
    int s = upperSlot(c);
    uint uw = upperWord(u), l = nodeChild(uw, BRUME_UPPER_SLOTS, s);
    if (l == BRUME_NO_CHILD) return nodeTile(uw, BRUME_UPPER_SLOTS, s);
    int s2 = lowerSlot(c);
    uint lw = lowerWord(l), f = nodeChild(lw, BRUME_LOWER_SLOTS, s2);
    if (f == BRUME_NO_CHILD) return nodeTile(lw, BRUME_LOWER_SLOTS, s2);
    return texelFetch(atlas, brickBase(f) + (c & 7), 0).r;
}

// The plain range of the slot at `level` (3 upper-sized, 2 lower-sized, 1 leaf-sized) holding c, or the
// range of the tile covering it, or 0 outside the tree, as DensityTree::plainRange.
Range plainAt(int level, ivec3 c)
{
    int r = rootAt(c);
    if (r < 0) return Range(0.0, 0.0);
    uint u = rootChild(uint(r));
    if (level == 3 || u == BRUME_NO_CHILD) return rootRange(uint(r), false);
    int s = upperSlot(c);
    uint uw = upperWord(u), l = nodeChild(uw, BRUME_UPPER_SLOTS, s);
    if (level == 2 || l == BRUME_NO_CHILD) return nodeRange(uw, BRUME_UPPER_SLOTS, s, false);
    return nodeRange(lowerWord(l), BRUME_LOWER_SLOTS, lowerSlot(c), false);
}

// ---------------------------------------------------------------------------------------------------------
// The integrator: the running result and what a segment adds to it.
vec3 resL = vec3(0.0), resT = vec3(1.0);
vec3 ro, rd;     // the ray in cell space, from its entry into the density box
float tBase;     // world t of ro from the eye
float jitter;
float stepT;     // MARCH: the step in world units along this ray

float lerp3(float c[8], vec3 f)
{
    float x00 = mix(c[0], c[4], f.x), x01 = mix(c[1], c[5], f.x), x10 = mix(c[2], c[6], f.x), x11 = mix(c[3], c[7], f.x);
    return mix(mix(x00, x01, f.z), mix(x10, x11, f.z), f.y);
}

// exp(x) - 1 to a few ulps for any x (Kahan's way: float has no expm1, and exp(x) - 1 loses the digits of
// a thin segment's emission).
float expm1f(float x)
{
    float u = exp(x);
    if (u == 1.0) return x;
    float um1 = u - 1.0;
    if (um1 == -1.0) return -1.0;
    return um1 * x / log(u);
}

// One segment of extinction tau and source s (radiance per unit extinction times extinction, per world
// unit), as the CPU's composite and closeStep: emission s / sigma (1 - exp(-tau)) behind T.
void compositeOptics(vec3 sigma, vec3 source, float len)
{
    for (int c = 0; c < 3; ++c) {
        float tau = sigma[c] * len;
#if defined(EMISSION) || defined(LIGHTS)
        float own = sigma[c] > 0.0 ? source[c] / sigma[c] * -expm1f(-tau) : source[c] * len;
        resL[c] += resT[c] * own;
#endif
        resT[c] *= exp(-tau);
    }
}

bool opaque() { return max(resT.x, max(resT.y, resT.z)) < threshold; }

// A piece of value integral I (exact segments): composited, or added to the shadow ray's integral.
bool addIntegral(float I)
{
#ifdef SHADOW_BUILD
    sumD += I;
    return sumD < stopAt;
#else
    compositeOptics(sigmaT, emissionRGB, I);
    return !opaque();
#endif
}

#ifdef TRANSFER
float tfValue(int i) { return tfData[5 * i]; }
vec4 tfColorOpacity(int i) { return vec4(tfData[5 * i + 1], tfData[5 * i + 2], tfData[5 * i + 3], tfData[5 * i + 4]); }
// The control points' colour and opacity at v: linear between points, constant beyond the ends.
vec4 tfAt(float v)
{
    if (tfCount == 1 || v <= tfValue(0)) return tfColorOpacity(0);
    if (v >= tfValue(tfCount - 1)) return tfColorOpacity(tfCount - 1);
    int lo = 0, hi = tfCount - 1;  // tfValue(lo) <= v < tfValue(hi)
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (v >= tfValue(mid)) lo = mid;
        else hi = mid;
    }
    float f = (v - tfValue(lo)) / (tfValue(hi) - tfValue(lo));
    return mix(tfColorOpacity(lo), tfColorOpacity(hi), f);
}
// -ln(1 - a) without losing a small a's digits.
float minusLog1m(float a) { return a < 1e-2 ? a * (1.0 + a * (0.5 + a * (1.0 / 3.0 + a * 0.25))) : -log(1.0 - a); }
#endif

#ifdef LIGHTS
vec3 lightPhase[4];  // per light along this ray: Henyey-Greenstein phase (directional lights: constant)

// The density integral to light l from cell-space point p (value v there), as ShadowCache::densityIntegral:
// trilinear between lattice points; nearest at stride 1, the point's own voxel centre moved along the
// light through the voxel's density.
float latticeFetch(int l, ivec3 i)
{
    return l == 0 ? texelFetch(shadowLattice0, i, 0).r : l == 1 ? texelFetch(shadowLattice1, i, 0).r
         : l == 2 ? texelFetch(shadowLattice2, i, 0).r : texelFetch(shadowLattice3, i, 0).r;
}
float latticeFiltered(int l, vec3 u)
{
    return l == 0 ? texture(shadowLattice0, u).r : l == 1 ? texture(shadowLattice1, u).r
         : l == 2 ? texture(shadowLattice2, u).r : texture(shadowLattice3, u).r;
}

float lightIntegral(int l, vec3 p, float v)
{
#ifndef TRILINEAR
    if (latticeStride == 1.0) {
        vec3 idx = p - 0.5;
        vec3 c = floor(idx + 0.5);
        float D = latticeFetch(l, ivec3(c - latticeLo));
        return max(0.0, D - v * dot(idx - c, lightGradient[l]));
    }
    vec3 q = (p - 0.5 - latticeLo) / latticeStride;
#else
    vec3 q = (p - latticeLo) / latticeStride;
#endif
#ifdef HARDWARE_FETCH
    return latticeFiltered(l, (q + 0.5) / latticeDims);
#else
    ivec3 i = clamp(ivec3(floor(q)), ivec3(0), ivec3(latticeDims) - 2);
    vec3 f = q - vec3(i);
    float c[8];
    for (int k = 0; k < 8; ++k) c[k] = latticeFetch(l, i + ivec3(k >> 2, (k >> 1) & 1, k & 1));
    return lerp3(c, f);
#endif
}
#endif

// The optics of a sample of value v at cell-space point p: extinction and source per world unit.
void optics(float v, vec3 p, out vec3 sigma, out vec3 source)
{
#ifdef TRANSFER
    vec4 co = tfAt(v);
    float kappa = tfUnitDistance > 0.0 ? minusLog1m(co.a) / tfUnitDistance : co.a;
    sigma = vec3(kappa);
    source = co.rgb * kappa;
#else
    sigma = sigmaT * v;
    source = emissionRGB * v;
#endif
#ifdef LIGHTS
    for (int l = 0; l < lightCount; ++l)
        source += sigmaS * v * lightPhase[l] * lightRadiance[l] * exp(-sigmaT * lightIntegral(l, p, v));
#endif
}

#ifdef MARCH
// The samples of the march inside [t0, t1): t = (k + jitter) h from the eye, each standing for a step h.
// VALUE is the value at t (an expression in t); the callers differ only in it, so the loop is a macro.
#define MARCH_SAMPLES(t0, t1, VALUE)                                                     \
    {                                                                                    \
        float k = ceil((tBase + (t0)) / stepT - jitter);                                \
        float t = (k + jitter) * stepT - tBase;                                          \
        if (t < (t0)) { k += 1.0; t = (k + jitter) * stepT - tBase; }                   \
        for (int guard = 0; t < (t1) && guard < 1000000; ++guard) {                     \
            float sampleValue = VALUE;                                                   \
            if (sampleValue > 0.0) {                                                     \
                vec3 sg, sc;                                                             \
                optics(sampleValue, ro + t * rd, sg, sc);                                \
                compositeOptics(sg, sc, stepT);                                          \
                if (opaque()) return false;                                              \
            }                                                                            \
            k += 1.0;                                                                    \
            t = (k + jitter) * stepT - tBase;                                            \
        }                                                                                \
        return true;                                                                     \
    }
#endif

bool segConstant(float t0, float t1, float v)
{
#ifdef PROJECTION
    if (blendMode == 2) {
        sumValue += v * (t1 - t0);
        sumLength += t1 - t0;
        anyData = true;
        return true;
    }
    take(v);
    return projectionGoesOn();
#elif defined(MARCH)
    MARCH_SAMPLES(t0, t1, v)
#else
    return addIntegral(v * (t1 - t0));
#endif
}

// A dual cell with corner values c (index dx*4 + dy*2 + dz) and its lowest corner ijk.
bool segCorners(float t0, float t1, ivec3 ijk, float c[8])
{
    float lo = c[0], hi = c[0];
    for (int k = 1; k < 8; ++k) { lo = min(lo, c[k]); hi = max(hi, c[k]); }
    if (hi <= 0.0) return true;
    if (lo == hi) return segConstant(t0, t1, lo);
    vec3 base = ro - vec3(ijk);
#ifdef PROJECTION
    float len = t1 - t0, h = len / 3.0;
    float f0 = lerp3(c, base + t0 * rd), f1 = lerp3(c, base + (t0 + h) * rd), f2 = lerp3(c, base + (t0 + 2.0 * h) * rd),
          f3 = lerp3(c, base + t1 * rd);
    if (blendMode == 2) {
        // Simpson's rule, exact for the cubic.
        sumValue += len * (f0 + 4.0 * lerp3(c, base + (t0 + 0.5 * len) * rd) + f3) / 6.0;
        sumLength += len;
        anyData = true;
        return true;
    }
    // The cubic stays within its corners' range.
    if (anyData && (blendMode == 0 ? hi <= best : lo >= best)) return true;
    // Its extremes: the ends and where its derivative vanishes (Newton's form through the four points, as
    // CellCubic).
    float d1 = (f1 - f0) / h, d2 = (f2 - 2.0 * f1 + f0) / (2.0 * h * h), d3 = (f3 - 3.0 * f2 + 3.0 * f1 - f0) / (6.0 * h * h * h);
    float A = 3.0 * d3, B = 2.0 * d2 - 6.0 * d3 * h, C = d1 - d2 * h + 2.0 * d3 * h * h;
    take(f0);
    take(f3);
    if (A != 0.0) {
        float disc = B * B - 4.0 * A * C;
        if (disc > 0.0) {
            float q = -0.5 * (B + (B < 0.0 ? -sqrt(disc) : sqrt(disc)));
            float r1 = q / A, r2 = q != 0.0 ? C / q : r1;
            if (r1 > 0.0 && r1 < len) take(lerp3(c, base + (t0 + r1) * rd));
            if (r2 > 0.0 && r2 < len) take(lerp3(c, base + (t0 + r2) * rd));
        }
    } else if (B != 0.0) {
        float r1 = -C / B;
        if (r1 > 0.0 && r1 < len) take(lerp3(c, base + (t0 + r1) * rd));
    }
    return projectionGoesOn();
#elif defined(MARCH)
    MARCH_SAMPLES(t0, t1, lerp3(c, base + t * rd))
#else
    // The value along the ray is a cubic: Simpson's rule integrates it exactly (the CPU's cellIntegral).
    float tm = 0.5 * (t0 + t1);
    float I = (t1 - t0) * (lerp3(c, base + t0 * rd) + 4.0 * lerp3(c, base + tm * rd) + lerp3(c, base + t1 * rd)) / 6.0;
    return addIntegral(I);
#endif
}

#if defined(TRILINEAR) && defined(HARDWARE_FETCH)
// The filtered value at cell-space point p of the leaf whose brick starts at texel b and whose origin is o.
float filtered(ivec3 b, ivec3 o, vec3 p) { return texture(atlas, (vec3(b) + (p - vec3(o)) + 0.5) / atlasTexels).r; }
#endif
#if defined(TRILINEAR)
// The same from the brick's eight texels around p, interpolated here in float.
float lerp3From(ivec3 b, ivec3 o, vec3 p)
{
    vec3 q = p - vec3(o);
    ivec3 i = clamp(ivec3(floor(q)), 0, 7);
    float c[8];
    for (int k = 0; k < 8; ++k) c[k] = texelFetch(atlas, b + i + ivec3(k >> 2, (k >> 1) & 1, k & 1), 0).r;
    return lerp3(c, q - vec3(i));
}
#endif

bool segLeaf(float t0, float t1, uint leaf, ivec3 origin);
#if !defined(MARCH)
bool leafCell(uint leaf, ivec3 o, ivec3 i, float t0, float t1);
#endif

// ---------------------------------------------------------------------------------------------------------
// The walk: a uniform DDA per level on a small stack, as include/brume/traverse/hdda.h (raycast_walk.glsl).
#include "raycast_walk.glsl"

#ifdef SHADOW_BUILD
// One lattice point: the density integral from its voxel centre towards the light.
void main()
{
    ivec3 q = ivec3(gl_GlobalInvocationID);
    if (any(greaterThanEqual(q, latticeSize))) return;
    vec3 indexPoint = latticeLo + latticeStride * vec3(q);
    vec3 world = (worldFromIndex * vec4(indexPoint, 1.0)).xyz;
    ro = (indexFromWorld * vec4(world, 1.0)).xyz + cellShift;
    rd = (indexFromWorld * vec4(toLight, 0.0)).xyz;
    walkRay(kInf);
    imageStore(latticeOut, q, vec4(sumD));
}
#elif defined(PROBE)
layout(std430, binding = 5) readonly buffer ProbeIn { int probeCells[]; };  // x, y, z per probe
layout(std430, binding = 6) writeonly buffer ProbeOut { float probeOut[]; };  // value, then lo, hi at levels 1, 2, 3
uniform int probeCount;
void main()
{
    int i = int(gl_WorkGroupID.x) * 64 + int(gl_LocalInvocationIndex);
    if (i >= probeCount) return;
    ivec3 c = ivec3(probeCells[3 * i], probeCells[3 * i + 1], probeCells[3 * i + 2]);
    Range r1 = plainAt(1, c), r2 = plainAt(2, c), r3 = plainAt(3, c);
    probeOut[7 * i] = valueAt(c);
    probeOut[7 * i + 1] = r1.lo;
    probeOut[7 * i + 2] = r1.hi;
    probeOut[7 * i + 3] = r2.lo;
    probeOut[7 * i + 4] = r2.hi;
    probeOut[7 * i + 5] = r3.lo;
    probeOut[7 * i + 6] = r3.hi;
}
#else
void main()
{
    ivec2 px = ivec2(gl_GlobalInvocationID.xy);
    if (px.x >= resolution.x || px.y >= resolution.y) return;
    // The camera ray through the pixel's centre, as Camera::ray.
    float sx = (2.0 * (float(px.x) + 0.5) / float(resolution.x) - 1.0) * halfWidth;
    float sy = (1.0 - 2.0 * (float(px.y) + 0.5) / float(resolution.y)) * halfWidth * aspect;
    vec3 o, d;
    if (perspective) {
        o = eye;
        d = normalize(forward + sx * right + sy * up);
    } else {
        o = eye + sx * right + sy * up;
        d = forward;
    }
    ro = (indexFromWorld * vec4(o, 1.0)).xyz + cellShift;
    rd = (indexFromWorld * vec4(d, 0.0)).xyz;
#ifdef MARCH
    jitter = pixelJitter(uvec2(px));
    stepT = stepVoxels / length(rd);
#endif
#ifdef LIGHTS
    for (int l = 0; l < lightCount; ++l) {
        // hgPhase(dot(-toLight, -d), g), as src/render/phase.h
        float cosTheta = dot(lightToLight[l], d), g = phaseG;
        float denom = 1.0 + g * g - 2.0 * g * cosTheta;
        lightPhase[l] = vec3(denom > 1e-12 ? (1.0 - g * g) / (4.0 * 3.14159265358979 * denom * sqrt(denom)) : 0.0);
    }
#endif
    walkRay(kInf);
#ifdef PROJECTION
    if (anyData) {
        float m = blendMode == 2 ? (sumLength > 0.0 ? sumValue / sumLength : 0.0) : best;
#ifdef TRANSFER
        vec4 co = tfAt(m);
        float a = clamp(co.a, 0.0, 1.0);
        resL = co.rgb * a;
        resT = vec3(1.0 - a);
#else
        resL = vec3(m * greyScale);
        resT = vec3(0.0);
#endif
    }
#endif
    vec3 rgb = resL + resT * (environment + background.rgb * background.a);
    float tAvg = (resT.x + resT.y + resT.z) / 3.0;
    imageStore(outImage, px, vec4(rgb, 1.0 - tAvg + tAvg * background.a));
}
#endif
