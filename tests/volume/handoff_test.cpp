// Volumes read in a child process arrive as the same bytes the parent would have built, and a buffer that
// does not hold a valid flat tree is refused, not walked.
#include "brume/core/error.h"
#include "brume/volume/builder.h"
#include "brume/volume/volume.h"

#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <unistd.h>

using namespace brume;

namespace {
std::string writeTestGrid(const std::string& name)
{
    std::mt19937 rng(7);
    std::uniform_int_distribution<int> pos(-5000, 5000);  // several root entries
    GridBuilder b(0.25);
    for (int i = 0; i < 3000; ++i) b.setVoxel({pos(rng), pos(rng) / 50, pos(rng) / 50}, float(rng() % 100) / 10.f);
    b.setVoxel({1, 2, 3}, -1.f);  // sanitised: counted on the way
    b.setTile(2, {0, 512, 0}, 0.75f);
    std::string path = ::testing::TempDir() + name + "_" + std::to_string(getpid()) + ".vdb";
    b.write(path, "density");
    return path;
}

bool sameBytes(const DensityTree& a, const DensityTree& b)
{
    return a.buffer().size == b.buffer().size && std::memcmp(a.buffer().bytes.get(), b.buffer().bytes.get(), a.buffer().size) == 0;
}
} // namespace

TEST(Handoff, ChildProcessLoadEqualsInProcessLoadByteForByte)
{
    const std::string path = writeTestGrid("handoff");
    setIsolatedLoading("");
    Volume here = loadVolume(path, "");
    setIsolatedLoading(BRUME_EXE);
    Volume there = loadVolume(path, "");
    setIsolatedLoading("");
    ASSERT_GT(here.tree.leaves.size(), 100u);
    EXPECT_TRUE(sameBytes(here.tree, there.tree));
    EXPECT_EQ(there.gridName, "density");
    EXPECT_EQ(there.file, path);
    EXPECT_EQ(there.sanitized.negative, 1u);
    EXPECT_EQ(there.worldFromIndex, here.worldFromIndex);
    EXPECT_EQ(there.voxelSize, here.voxelSize);
    EXPECT_EQ(there.tree.densityMin, here.tree.densityMin);
    EXPECT_EQ(there.tree.densityMax, here.tree.densityMax);
    EXPECT_EQ(there.tree.valueAt({0, 600, 0}), 0.75f);
    std::remove(path.c_str());
}

TEST(Handoff, ChildProcessErrorsNameTheFile)
{
    setIsolatedLoading(BRUME_EXE);
    const std::string missing = ::testing::TempDir() + "no_such_file.vdb";
    try {
        loadVolume(missing, "");
        ADD_FAILURE() << "no error";
    } catch (const IoError& e) {
        EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
    }
    setIsolatedLoading("");
}

TEST(Handoff, BuffersThatAreNotAValidTreeAreRefused)
{
    const std::string path = writeTestGrid("handoff_bad");
    Volume v = loadVolume(path, "");
    std::remove(path.c_str());
    const TreeBuffer& good = v.tree.buffer();
    auto copy = [&](size_t size) {
        TreeBuffer b = TreeBuffer::onHeap(size);
        std::memcpy(b.bytes.get(), good.bytes.get(), std::min(size, good.size));
        return b;
    };
    EXPECT_NO_THROW(DensityTree::fromBuffer(copy(good.size), "x"));
    EXPECT_THROW(DensityTree::fromBuffer(copy(good.size - BRUME_SECTION_BYTES), "x"), IoError);  // cut
    EXPECT_THROW(DensityTree::fromBuffer(copy(16), "x"), IoError);
    TreeBuffer magic = copy(good.size);
    magic.bytes.get()[0] ^= 1;
    EXPECT_THROW(DensityTree::fromBuffer(magic, "x"), IoError);
    // A lower node naming a leaf past the end.
    TreeBuffer child = copy(good.size);
    const FlatHeader& h = *reinterpret_cast<const FlatHeader*>(child.bytes.get());
    auto* lower = reinterpret_cast<LowerNode*>(child.bytes.get() + size_t(h.lowerOffset) * BRUME_SECTION_BYTES);
    lower->child[5] = h.leafCount;
    EXPECT_THROW(DensityTree::fromBuffer(child, "x"), IoError);
    // A section pushed past the end.
    TreeBuffer section = copy(good.size);
    reinterpret_cast<FlatHeader*>(section.bytes.get())->leafOffset = h.totalUnits;
    EXPECT_THROW(DensityTree::fromBuffer(section, "x"), IoError);
}
