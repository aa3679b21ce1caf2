#version 430
// Every struct of the flat tree in std430 buffers, as the GPU raycaster will read them; layout_test.sh
// compares glslang's reflection of it with the C++ offsets (tests/tools/layout_offsets.cpp).
#extension GL_GOOGLE_include_directive : require
#include "brume/volume/flat_layout.h"
layout(local_size_x = 1) in;
layout(std430, binding = 0) readonly buffer Header { FlatHeader header; };
layout(std430, binding = 1) readonly buffer Roots { RootEntry roots[]; };
layout(std430, binding = 2) readonly buffer Uppers { FlatUpper uppers[]; };
layout(std430, binding = 3) readonly buffer Lowers { FlatLower lowers[]; };
layout(std430, binding = 4) readonly buffer Leaves { FlatLeaf leaves[]; };
layout(std430, binding = 5) buffer Out { float result; };
void main() { result = float(header.magic) + roots[0].tile + uppers[0].tile[0] + lowers[0].tile[0] + leaves[0].v[0]; }
