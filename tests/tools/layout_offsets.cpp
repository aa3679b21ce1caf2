// Prints, for every member of the flat tree's structs (flat_layout.h), its byte offset and the stride of
// the buffer array holding it, as C++ lays them out, named the way glslang's reflection names them.
#include "brume/volume/flat_layout.h"

#include <cstddef>
#include <cstdio>
#include <string>

using namespace brume;

namespace {
void line(const std::string& name, size_t offset, size_t stride) { std::printf("%s %zu %zu\n", name.c_str(), offset, stride); }

void coord(const std::string& name, size_t at, size_t stride)
{
    line(name + ".x", at + offsetof(Coord, x), stride);
    line(name + ".y", at + offsetof(Coord, y), stride);
    line(name + ".z", at + offsetof(Coord, z), stride);
}

void range(const std::string& name, size_t at, size_t stride)
{
    line(name + ".lo", at + offsetof(Range, lo), stride);
    line(name + ".hi", at + offsetof(Range, hi), stride);
}

template <class Node>
void internal(const std::string& name)
{
    const size_t s = sizeof(Node);
    coord(name + ".origin", offsetof(Node, origin), s);
    for (int h = 0; h < 2; ++h) {
        coord(name + ".contentLo[" + std::to_string(h) + "]", offsetof(Node, contentLo) + h * sizeof(Coord), s);
        coord(name + ".contentHi[" + std::to_string(h) + "]", offsetof(Node, contentHi) + h * sizeof(Coord), s);
    }
    line(name + ".child", offsetof(Node, child), s);
    line(name + ".tile", offsetof(Node, tile), s);
    for (int i : {0, 1, int(sizeof(Node::plain) / sizeof(Range)) - 1}) {
        range(name + ".plain[" + std::to_string(i) + "]", offsetof(Node, plain) + i * sizeof(Range), s);
        range(name + ".halo[" + std::to_string(i) + "]", offsetof(Node, halo) + i * sizeof(Range), s);
    }
}
} // namespace

int main()
{
    line("header.magic", offsetof(FlatHeader, magic), 0);
    line("header.version", offsetof(FlatHeader, version), 0);
    line("header.rootCount", offsetof(FlatHeader, rootCount), 0);
    line("header.upperCount", offsetof(FlatHeader, upperCount), 0);
    line("header.lowerCount", offsetof(FlatHeader, lowerCount), 0);
    line("header.leafCount", offsetof(FlatHeader, leafCount), 0);
    line("header.rootOffset", offsetof(FlatHeader, rootOffset), 0);
    line("header.upperOffset", offsetof(FlatHeader, upperOffset), 0);
    line("header.lowerOffset", offsetof(FlatHeader, lowerOffset), 0);
    line("header.leafOffset", offsetof(FlatHeader, leafOffset), 0);
    line("header.totalUnits", offsetof(FlatHeader, totalUnits), 0);
    line("header.hasDensity", offsetof(FlatHeader, hasDensity), 0);
    coord("header.densityMin", offsetof(FlatHeader, densityMin), 0);
    coord("header.densityMax", offsetof(FlatHeader, densityMax), 0);
    const size_t rs = sizeof(RootEntry);
    coord("roots[0].origin", offsetof(RootEntry, origin), rs);
    line("roots[0].child", offsetof(RootEntry, child), rs);
    line("roots[0].tile", offsetof(RootEntry, tile), rs);
    range("roots[0].plain", offsetof(RootEntry, plain), rs);
    range("roots[0].halo", offsetof(RootEntry, halo), rs);
    internal<FlatUpper>("uppers[0]");
    internal<FlatLower>("lowers[0]");
    coord("leaves[0].origin", offsetof(FlatLeaf, origin), sizeof(FlatLeaf));
    line("leaves[0].v", offsetof(FlatLeaf, v), sizeof(FlatLeaf));
    return 0;
}
