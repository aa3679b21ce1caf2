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

// The header's fields as 32-bit words from the buffer's start (the word accessors below give the rest).
#define BRUME_HEADER_ROOT_COUNT 2u
#define BRUME_HEADER_ROOT_OFFSET 6u
#define BRUME_HEADER_UPPER_OFFSET 7u
#define BRUME_HEADER_LOWER_OFFSET 8u
#define BRUME_HEADER_HAS_DENSITY 11u
#define BRUME_ROOT_WORDS 9u        // a RootEntry's size
#define BRUME_NODE_HEAD_WORDS 15u  // a FlatUpper's or FlatLower's origin, contentLo and contentHi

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

// The layout in 32-bit words, as the GPU raycaster reads the buffer (a GLSL block declared with these
// structs' big arrays makes Mesa's linker list every element, which takes minutes): the word of each field
// the raycaster reads, given the word where its entry or node starts. Both languages compile these
// (constexpr in C++); tree.cpp checks each against the structs' offsetof, so a field moved above moves here
// or the build stops.
#ifdef __cplusplus
#define BRUME_LAYOUT_FN constexpr inline
#else
#define BRUME_LAYOUT_FN
#endif
// The first word of a section whose offset (in BRUME_SECTION_BYTES) the header holds.
BRUME_LAYOUT_FN uint sectionWord(uint units) { return units * (BRUME_SECTION_BYTES / 4u); }
BRUME_LAYOUT_FN uint rootEntryWord(uint section, uint e) { return section + e * BRUME_ROOT_WORDS; }
BRUME_LAYOUT_FN uint rootOriginWord(uint entry) { return entry; }
BRUME_LAYOUT_FN uint rootChildWord(uint entry) { return entry + 3u; }
BRUME_LAYOUT_FN uint rootTileWord(uint entry) { return entry + 4u; }
BRUME_LAYOUT_FN uint rootRangeWord(uint entry, bool halo) { return entry + (halo ? 7u : 5u); }
// An internal node of `slots` slots (BRUME_UPPER_SLOTS or BRUME_LOWER_SLOTS).
BRUME_LAYOUT_FN uint nodeWords(uint slots) { return BRUME_NODE_HEAD_WORDS + 6u * slots; }
BRUME_LAYOUT_FN uint nodeWord(uint section, uint slots, uint n) { return section + n * nodeWords(slots); }
// contentLo (hi false) or contentHi, without (halo false) or with the halo.
BRUME_LAYOUT_FN uint nodeContentWord(uint node, bool hi, bool halo) { return node + 3u + (hi ? 6u : 0u) + (halo ? 3u : 0u); }
BRUME_LAYOUT_FN uint nodeChildWord(uint node, uint slots, uint s) { return node + BRUME_NODE_HEAD_WORDS + s; }
BRUME_LAYOUT_FN uint nodeTileWord(uint node, uint slots, uint s) { return node + BRUME_NODE_HEAD_WORDS + slots + s; }
BRUME_LAYOUT_FN uint nodeRangeWord(uint node, uint slots, uint s, bool halo)
{
    return node + BRUME_NODE_HEAD_WORDS + (halo ? 4u : 2u) * slots + 2u * s;
}

#ifdef __cplusplus
} // namespace brume
#endif
#endif
