// The flat tree's layout, read by C++ and by GLSL (std430): one contiguous buffer of plain structs, a
// header followed by four sections (root entries, upper nodes, lower nodes, leaves) that start at
// multiples of BRUME_SECTION_BYTES, each node naming its children by 32-bit index into the next section.
// Everything here is valid C++ and GLSL: only int, uint and float members and fixed arrays, each 4 bytes
// aligned, so std430 and the C++ ABI place every member at the same offset (tests/volume/layout_test.sh
// checks both sides). The C++ view and builder are in tree.h.
#ifndef BRUME_FLAT_LAYOUT_H
#define BRUME_FLAT_LAYOUT_H

#define BRUME_FLAT_MAGIC 0x454d5242u  // "BRME"
#define BRUME_FLAT_VERSION 1u
#define BRUME_NO_CHILD 0xffffffffu
#define BRUME_SECTION_BYTES 256u  // section offsets are in these units (a 32-bit offset reaches 1 TiB)
#define BRUME_UPPER_SLOTS 32768   // 32^3 lower-node-sized slots
#define BRUME_LOWER_SLOTS 4096    // 16^3 leaf-sized slots
#define BRUME_LEAF_VALUES 729     // 9^3: the leaf's 8^3 voxels and one layer of its +x, +y, +z neighbours

// The same layout in 32-bit words, as the GPU raycaster reads the buffer (a GLSL block declared with these
// structs' big arrays makes Mesa's linker list every element, which takes minutes). tree.cpp checks each
// against the structs below.
#define BRUME_HEADER_ROOT_COUNT 2u   // FlatHeader words: rootCount, then the section offsets and hasDensity
#define BRUME_HEADER_ROOT_OFFSET 6u
#define BRUME_HEADER_UPPER_OFFSET 7u
#define BRUME_HEADER_LOWER_OFFSET 8u
#define BRUME_HEADER_HAS_DENSITY 11u
#define BRUME_ROOT_WORDS 9u          // RootEntry: origin 0-2, child 3, tile 4, plain 5-6, halo 7-8
#define BRUME_NODE_HEAD_WORDS 15u    // FlatUpper, FlatLower: origin 0-2, contentLo 3-8, contentHi 9-14, then
                                     // child[S], tile[S], plain[S] (2 words each), halo[S] (2 words each)

#ifdef __cplusplus
#include "brume/core/types.h"

#include <cstdint>

namespace brume {
using uint = uint32_t;
#else
struct Coord {
    int x;
    int y;
    int z;
};
struct Range {
    float lo;
    float hi;
};
#endif

struct FlatHeader {
    uint magic;
    uint version;
    uint rootCount;
    uint upperCount;
    uint lowerCount;
    uint leafCount;
    uint rootOffset;  // in BRUME_SECTION_BYTES from the buffer's start
    uint upperOffset;
    uint lowerOffset;
    uint leafOffset;
    uint totalUnits;   // the buffer's size in BRUME_SECTION_BYTES
    uint hasDensity;   // 1 when some value > 0; then densityMin and densityMax bound those voxels
    Coord densityMin;  // inclusive index bounds
    Coord densityMax;
};

// A 4096^3 region of index space: an upper node (child) or a tile.
struct RootEntry {
    Coord origin;  // a multiple of 4096
    uint child;    // index into the upper nodes, or BRUME_NO_CHILD
    float tile;
    Range plain;  // the values inside
    Range halo;   // with the +1 voxel the trilinear filter reads
};

// For each slot: its child (or BRUME_NO_CHILD and its tile value) and its value ranges. contentLo and
// contentHi bound, in cell space [lo, hi), the slots with density, without (0) and with (1) the halo.
struct FlatUpper {
    Coord origin;
    Coord contentLo[2];
    Coord contentHi[2];
    uint child[BRUME_UPPER_SLOTS];
    float tile[BRUME_UPPER_SLOTS];
    Range plain[BRUME_UPPER_SLOTS];
    Range halo[BRUME_UPPER_SLOTS];
};

struct FlatLower {
    Coord origin;
    Coord contentLo[2];
    Coord contentHi[2];
    uint child[BRUME_LOWER_SLOTS];
    float tile[BRUME_LOWER_SLOTS];
    Range plain[BRUME_LOWER_SLOTS];
    Range halo[BRUME_LOWER_SLOTS];
};

// Values indexed (x * 9 + y) * 9 + z from the origin.
struct FlatLeaf {
    Coord origin;
    float v[BRUME_LEAF_VALUES];
};

#ifdef __cplusplus
} // namespace brume
#endif
#endif
