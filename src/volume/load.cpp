#include "brume/core/error.h"
#include "brume/volume/volume.h"
#include "from_grid.h"
#include "handoff.h"
#include "isolate.h"
#include "read_grids.h"
#include "vdb_layout.h"

#include <openvdb/io/File.h>
#include <openvdb/io/Stream.h>

#include <chrono>
#include <cmath>
#include <sstream>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <sys/stat.h>

namespace brume {
namespace {

// io::File's own messages are long and sometimes name no file; ours always names it.
void checkReadable(const std::string& path)
{
    struct stat st{};
    if (stat(path.c_str(), &st) != 0) throw IoError(path + ": no such file");
    if (S_ISDIR(st.st_mode)) throw IoError(path + ": is a folder, not a .vdb file");
    if (st.st_size == 0) throw IoError(path + ": file is empty");
    char magic[8] = {};
    if (FILE* f = std::fopen(path.c_str(), "rb")) {
        size_t n = std::fread(magic, 1, sizeof magic, f);
        std::fclose(f);
        if (n == sizeof magic && std::memcmp(magic, "NanoVDB", 7) == 0)
            throw IoError(path + ": is a NanoVDB file; brume reads OpenVDB .vdb files");
    } else {
        throw IoError(path + ": cannot open: " + std::strerror(errno));
    }
}

std::string oneLine(std::string s)
{
    for (char& c : s)
        if (c == '\n' || c == '\r') c = ' ';
    return s;
}

// OpenVDB records, when it writes a grid, its active voxel count and bounding box; a grid that loads but
// disagrees with them was truncated or corrupted on the way.
void checkAgainstFileMetadata(const std::string& path, const openvdb::GridBase& g)
{
    const std::string name = "grid '" + g.getName() + "'";
    if (auto count = g.getMetadata<openvdb::Int64Metadata>("file_voxel_count")) {
        auto loaded = openvdb::Int64(g.activeVoxelCount());
        if (loaded != count->value())
            throw IoError(path + ": " + name + " has " + std::to_string(loaded) + " active voxels but the file says " +
                          std::to_string(count->value()) + " (truncated or corrupt)");
    }
    auto lo = g.getMetadata<openvdb::Vec3IMetadata>("file_bbox_min");
    auto hi = g.getMetadata<openvdb::Vec3IMetadata>("file_bbox_max");
    if (lo && hi && g.activeVoxelCount() > 0) {
        openvdb::CoordBBox box = g.evalActiveVoxelBoundingBox();
        if (box.min().asVec3i() != lo->value() || box.max().asVec3i() != hi->value())
            throw IoError(path + ": " + name + "'s active bounding box disagrees with the file's own (truncated or corrupt)");
    }
}

// What OpenVDB reads without complaint but brume cannot render: a transform that is singular or not
// finite (OpenVDB throws only when the map is first used), a background that is not a number.
void checkTransformAndBackground(const std::string& path, const openvdb::GridBase& g)
{
    const std::string name = "grid '" + g.getName() + "'";
    try {
        openvdb::math::MapBase::ConstPtr map = g.transform().baseMap();
        openvdb::Vec3d vs = map->voxelSize();
        bool ok = std::isfinite(vs[0]) && std::isfinite(vs[1]) && std::isfinite(vs[2]) && vs[0] > 0 && vs[1] > 0 && vs[2] > 0;
        if (ok && map->isLinear()) {
            openvdb::Mat4d m = map->getAffineMap()->getMat4();
            for (int i = 0; i < 4; ++i)
                for (int j = 0; j < 4; ++j) ok = ok && std::isfinite(m(i, j));
            double det = m.getMat3().det();
            ok = ok && std::isfinite(det) && det != 0.0;
        }
        if (!ok)
            throw IoError(path + ": " + name + " has voxel size " + std::to_string(vs[0]) + " x " + std::to_string(vs[1]) +
                          " x " + std::to_string(vs[2]) + ", or a singular or non-finite transform");
    } catch (const openvdb::Exception& e) {
        throw IoError(path + ": " + name + " has a singular or non-finite transform (" + oneLine(e.what()) + ")");
    }
    double background = 0.0;
    if (auto f = dynamic_cast<const openvdb::FloatGrid*>(&g)) background = double(f->background());
    else if (auto d = dynamic_cast<const openvdb::DoubleGrid*>(&g)) background = d->background();
    if (!std::isfinite(background))
        throw IoError(path + ": " + name + " has background " + std::to_string(background) + ", which is not a density");
}

std::string gIsolationExe;  // set by the program: read untrusted files in a child process first

openvdb::GridPtrVecPtr readAllGrids(const std::string& path)
{
    initOpenVdb();
    ReadingFile reading(path);
    checkReadable(path);
    checkVdbLayout(path);
    if (!gIsolationExe.empty()) runIsolated(gIsolationExe, {"__check-vdb", path}, path);
    openvdb::GridPtrVecPtr grids;
    try {
        openvdb::io::File file(path);
        // Eager: with delayed leaf loading OpenVDB 10 is not exception-safe, and it reads a leaf whose
        // compressed size is corrupt (2^31) without any error (bad_input.size-leaf-chunk-2e31-*).
        file.open(/*delayLoad=*/false);
        grids = file.getGrids();
        file.close();
    } catch (const openvdb::Exception& e) {
        throw IoError(path + ": cannot read as a .vdb file: " + oneLine(e.what()));
    } catch (const std::exception& e) {
        throw IoError(path + ": cannot read as a .vdb file: " + oneLine(e.what()));
    }
    if (grids)
        for (const auto& g : *grids) {
            checkTransformAndBackground(path, *g);
            checkAgainstFileMetadata(path, *g);
        }
    if (!grids || grids->empty()) {
        // OpenVDB reads a cut header as a file of no grids; a real one is at least as long as an empty file.
        std::ostringstream empty;
        openvdb::io::Stream(empty).write(openvdb::GridCPtrVec());
        struct stat st{};
        if (stat(path.c_str(), &st) == 0 && size_t(st.st_size) < empty.str().size())
            throw IoError(path + ": truncated .vdb header (" + std::to_string(st.st_size) + " bytes)");
        // Render, info and convert alike: a file of no grids has nothing to show.
        throw IoError(path + ": holds no grids (empty or truncated file)");
    }
    return grids;
}

} // namespace

void setIsolatedLoading(const std::string& exe) { gIsolationExe = exe; }

openvdb::GridPtrVecPtr readGridsChecked(const std::string& path) { return readAllGrids(path); }

int checkFileMain(const std::string& path)
{
    try {
        readAllGrids(path);
    } catch (const Error& e) {
        std::fprintf(stderr, "%s\n", e.what());
        return 1;
    }
    return 0;
}

Volume loadVolume(const std::string& path, const std::string& gridName, const InputOptions& options)
{
    if (!gIsolationExe.empty())
        return std::move(loadInChildProcess(gIsolationExe, HandoffKind::Density, path, gridName, options).at(0));
    return loadVolumeHere(path, gridName, options, TreeBuffer::onHeap);
}

std::vector<Volume> loadVectorComponents(const std::string& path, const std::string& gridName, bool signedParts)
{
    if (!gIsolationExe.empty()) {
        std::vector<Volume> parts = loadInChildProcess(gIsolationExe, signedParts ? HandoffKind::SignedComponents : HandoffKind::Components,
                                                       path, gridName, {});
        if (parts.size() != (signedParts ? 6u : 3u))
            throw IoError(path + ": the reading process handed over " + std::to_string(parts.size()) + " components");
        return parts;
    }
    return loadComponentsHere(path, gridName, TreeBuffer::onHeap, signedParts);
}

Volume loadVolumeHere(const std::string& path, const std::string& gridName, const InputOptions& options,
                      const TreeBuilder::Allocate& allocate)
{
    const auto start = std::chrono::steady_clock::now();
    openvdb::GridPtrVecPtr grids = readAllGrids(path);
    std::vector<std::string> notes;
    openvdb::GridBase::Ptr chosen = chooseDensityGrid(*grids, gridName, path, &notes);
    openvdb::FloatGrid::Ptr density = asDensityGrid(chosen, path, options, notes);
    chosen.reset();
    grids.reset();  // only the density grid is kept while the tree is built
    const auto read = std::chrono::steady_clock::now();
    Volume vol = volumeFromGrid(*density, path, options.keepNegative, allocate);
    for (const std::string& n : notes) vol.notes.push_back("note: " + path + ": " + n);
    vol.loadTimes.read = std::chrono::duration<double>(read - start).count();
    vol.loadTimes.build = std::chrono::duration<double>(std::chrono::steady_clock::now() - read).count();
    return vol;
}

std::vector<Volume> loadComponentsHere(const std::string& path, const std::string& gridName,
                                       const TreeBuilder::Allocate& allocate, bool signedParts)
{
    openvdb::GridPtrVecPtr grids = readAllGrids(path);
    const char* what = signedParts ? "velocity" : "colour";
    openvdb::GridBase::Ptr chosen;
    try {
        chosen = findGrid(*grids, gridName, path);
    } catch (const IoError& e) {
        throw IoError(std::string(e.what()) + " (for the " + what + ")");
    }
    auto vec = openvdb::gridPtrCast<openvdb::Vec3SGrid>(chosen);
    if (!vec) throw IoError(path + ": grid '" + gridName + "' holds " + chosen->valueType() + " values, not vec3s " + (signedParts ? "velocities" : "colours"));
    std::vector<Volume> out;
    // Signed: the positive parts of x, y, z, then the negative parts negated (a tree holds no negative values).
    for (int part = 0; part < (signedParts ? 6 : 3); ++part) {
        const int k = part % 3;
        const float sign = part < 3 ? 1.f : -1.f;
        auto comp = openvdb::FloatGrid::create(0.f);
        comp->setTransform(vec->transform().copy());
        comp->setName(gridName + "[" + std::to_string(k) + "]" + (signedParts ? (part < 3 ? "+" : "-") : ""));
        auto acc = comp->getAccessor();
        for (auto it = vec->cbeginValueOn(); it; ++it) {
            float v = (*it)[k];
            if (signedParts) v = std::max(0.f, sign * v);
            if (it.isVoxelValue()) acc.setValue(it.getCoord(), v);
            else comp->tree().fill(it.getBoundingBox(), v, true);
        }
        out.push_back(volumeFromGrid(*comp, path, false, allocate));
    }
    return out;
}

namespace {

inline double magnitude(double v) { return v; }
inline double magnitude(const openvdb::Vec3s& v) { return double(v.length()); }
inline double magnitude(const openvdb::Vec3d& v) { return v.length(); }

// Range of the active values (their magnitude for vectors); false when g is not a GridT.
template <class GridT>
bool activeRange(const openvdb::GridBase::Ptr& g, GridInfo& info, const char* note)
{
    auto typed = openvdb::gridPtrCast<GridT>(g);
    if (!typed) return false;
    bool first = true;
    for (auto it = typed->cbeginValueOn(); it; ++it) {
        double m = magnitude(*it);
        if (first) { info.valueMin = info.valueMax = m; first = false; }
        info.valueMin = std::min(info.valueMin, m);
        info.valueMax = std::max(info.valueMax, m);
    }
    info.hasRange = !first;
    info.rangeNote = note;
    return true;
}

} // namespace

std::vector<GridInfo> inspectFile(const std::string& path)
{
    openvdb::GridPtrVecPtr grids = readAllGrids(path);
    std::vector<GridInfo> out;
    if (!grids) return out;
    for (const auto& g : *grids) {
        GridInfo info;
        info.name = g->getName();
        info.type = g->valueType();
        info.gridClass = openvdb::GridBase::gridClassToString(g->getGridClass());
        info.activeVoxels = g->activeVoxelCount();
        openvdb::CoordBBox box = g->evalActiveVoxelBoundingBox();
        info.emptyBounds = box.empty();
        if (!box.empty()) {
            for (int k = 0; k < 3; ++k) {
                info.indexMin[k] = box.min()[k];
                info.indexMax[k] = box.max()[k];
            }
            openvdb::BBoxd wb = g->transform().indexToWorld(
                openvdb::BBoxd(box.min().asVec3d() - 0.5, box.max().asVec3d() + 0.5));
            for (int k = 0; k < 3; ++k) {
                info.worldMin[k] = wb.min()[k];
                info.worldMax[k] = wb.max()[k];
            }
        }
        openvdb::Vec3d vs = g->voxelSize();
        for (int k = 0; k < 3; ++k) info.voxelSize[k] = vs[k];
        info.memoryBytes = g->memUsage();
        info.leafCount = g->baseTree().leafCount();
        if (auto f = openvdb::gridPtrCast<openvdb::FloatGrid>(g)) info.background = f->background(), info.hasBackground = true;
        else if (auto d = openvdb::gridPtrCast<openvdb::DoubleGrid>(g)) info.background = d->background(), info.hasBackground = true;
        else if (auto i = openvdb::gridPtrCast<openvdb::Int32Grid>(g)) info.background = i->background(), info.hasBackground = true;
        else if (auto l = openvdb::gridPtrCast<openvdb::Int64Grid>(g)) info.background = double(l->background()), info.hasBackground = true;
        PointGridInfo points = describePoints(g);
        info.isPoints = points.isPoints;
        info.pointCount = points.count;
        info.pointAttributes = points.attributes;
        activeRange<openvdb::FloatGrid>(g, info, "") || activeRange<openvdb::DoubleGrid>(g, info, "") ||
            activeRange<openvdb::Int32Grid>(g, info, "") || activeRange<openvdb::Int64Grid>(g, info, "") ||
            activeRange<openvdb::Vec3SGrid>(g, info, "magnitude") ||
            activeRange<openvdb::Vec3DGrid>(g, info, "magnitude");
        out.push_back(info);
    }
    return out;
}

} // namespace brume
