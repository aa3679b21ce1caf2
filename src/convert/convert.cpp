#include "brume/convert/convert.h"
#include "brume/core/error.h"
#include "brume/core/sniff.h"
#include "dense.h"
#include "from_grid.h"
#include "read_grids.h"
#include "vdb_log.h"
#include "winding.h"

#define NANOVDB_USE_ZIP
#define NANOVDB_USE_BLOSC
#include <nanovdb/util/GridValidator.h>
#include <nanovdb/util/IO.h>
#include <nanovdb/util/NanoToOpenVDB.h>
#include <nanovdb/util/OpenToNanoVDB.h>

#include <openvdb/io/File.h>
#include <openvdb/tools/ChangeBackground.h>
#include <openvdb/tools/Clip.h>
#include <openvdb/tools/Dense.h>
#include <openvdb/tools/GridTransformer.h>
#include <openvdb/tools/LevelSetUtil.h>
#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/tools/Prune.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sys/stat.h>
#include <unistd.h>

namespace brume {
namespace {

using openvdb::FloatGrid;

std::string lower(std::string s)
{
    for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

bool endsWith(const std::string& s, const std::string& t)
{
    return s.size() >= t.size() && s.compare(s.size() - t.size(), t.size(), t) == 0;
}

openvdb::math::Transform::Ptr transformFrom(const glm::dmat4& m, const std::string& path)
{
    // GLM columns are OpenVDB's rows (OpenVDB multiplies row vectors).
    openvdb::Mat4d M;
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) M(c, r) = m[c][r];
    double det = M.getMat3().det();
    if (!std::isfinite(det) || std::abs(det) < 1e-300)
        throw IoError(path + ": the file's voxel-to-world matrix is singular or not finite");
    try {
        return openvdb::math::Transform::createLinearTransform(M);
    } catch (const openvdb::Exception& e) {
        throw IoError(path + ": the file's voxel-to-world matrix cannot be a VDB transform (" + std::string(e.what()) + ")");
    }
}

// A dense array as a grid of its true values. Its lowest value, where that is below 0 (CT air at -1024 HU),
// is the background (the empty value outside the data), else 0; every voxel that is not the background
// becomes an active voxel (NaN kept only with --keep-nan). Loading such a grid as values stores it less its
// background (volumeFromGrid), so .vdb, .nvdb and the scan itself render alike.
FloatGrid::Ptr gridFromDense(const DenseGrid& d, const std::string& path)
{
    float lowest = 0.f;
    for (float v : d.values)
        if (std::isfinite(v)) lowest = std::min(lowest, v);
    auto grid = FloatGrid::create(lowest);
    grid->setTransform(transformFrom(d.worldFromIndex, path));
    grid->setGridClass(lowest < 0.f ? openvdb::GRID_UNKNOWN : openvdb::GRID_FOG_VOLUME);
    auto acc = grid->getAccessor();
    for (int64_t k = 0; k < d.n[2]; ++k)
        for (int64_t j = 0; j < d.n[1]; ++j)
            for (int64_t i = 0; i < d.n[0]; ++i) {
                const float v = d.at(i, j, k);
                if (v != lowest) acc.setValue(openvdb::Coord(int(i), int(j), int(k)), v);
            }
    return grid;
}

// Open meshes and edges shared by more than two triangles have no well-defined inside.
size_t badEdges(const TriMesh& m)
{
    // Each edge as one sorted 64-bit key; a closed manifold mesh has every key exactly twice.
    std::vector<uint64_t> keys;
    keys.reserve(m.triangles.size() * 3);
    for (const glm::uvec3& t : m.triangles)
        for (int e = 0; e < 3; ++e) {
            uint32_t a = t[e], b = t[(e + 1) % 3];
            keys.push_back(uint64_t(std::min(a, b)) << 32 | std::max(a, b));
        }
    std::sort(keys.begin(), keys.end());
    size_t bad = 0;
    for (size_t i = 0; i < keys.size();) {
        size_t j = i;
        while (j < keys.size() && keys[j] == keys[i]) ++j;
        bad += j - i != 2;
        i = j;
    }
    return bad;
}

// What a conversion may allocate: the memory the kernel says is available (MemAvailable), or half the
// physical memory where /proc does not say.
double availableMemory()
{
    if (FILE* f = std::fopen("/proc/meminfo", "r")) {
        char line[256];
        while (std::fgets(line, sizeof line, f)) {
            unsigned long long kb = 0;
            if (std::sscanf(line, "MemAvailable: %llu kB", &kb) == 1) {
                std::fclose(f);
                return double(kb) * 1024.0;
            }
        }
        std::fclose(f);
    }
    return 0.5 * double(sysconf(_SC_PHYS_PAGES)) * double(sysconf(_SC_PAGE_SIZE));
}

// Refuses, before anything is allocated, a grid of about `voxels` active voxels that would not fit in
// memory, naming the voxel size that would (the count scales as voxelSize^-power).
void checkFits(double voxels, double bytesPerVoxel, double voxelSize, double power, const std::string& what)
{
    const double need = voxels * bytesPerVoxel, have = availableMemory();
    if (need <= have) return;
    char b[512];
    std::snprintf(b, sizeof b,
                  "convert: %s at voxel size %g would make about %.3g voxels (%.1f GB), more than the %.1f GB of memory "
                  "available; voxel size %.3g fits",
                  what.c_str(), voxelSize, voxels, need / 1e9, have / 1e9, voxelSize * std::pow(1.25 * need / have, 1.0 / power));
    throw UsageError(b);
}

// The volume a closed, consistently oriented mesh encloses (the sum of signed tetrahedra from the origin,
// in double) and its surface area.
void enclosedVolume(const TriMesh& m, double& volume, double& area)
{
    volume = area = 0.0;
    for (const glm::uvec3& t : m.triangles) {
        glm::dvec3 a(m.points[t.x]), b(m.points[t.y]), c(m.points[t.z]);
        volume += glm::dot(a, glm::cross(b, c)) / 6.0;
        area += 0.5 * glm::length(glm::cross(b - a, c - a));
    }
    volume = std::abs(volume);  // an inside-out mesh encloses the same volume
}

// How much a closed mesh bends, for the volume check (gridFromMesh): the sum over edges shared by two
// triangles of length x (psi + 2 tan(psi / 2)), psi the angle between their normals. tan is capped at 160
// degrees: a sharper edge loses at most the voxels within h of it, h^2 per unit length.
double edgeBending(const TriMesh& m)
{
    std::vector<std::pair<uint64_t, uint32_t>> edges;  // (sorted vertex pair, triangle)
    edges.reserve(m.triangles.size() * 3);
    for (uint32_t t = 0; t < m.triangles.size(); ++t)
        for (int e = 0; e < 3; ++e) {
            const uint32_t a = m.triangles[t][e], b = m.triangles[t][(e + 1) % 3];
            edges.push_back({uint64_t(std::min(a, b)) << 32 | std::max(a, b), t});
        }
    std::sort(edges.begin(), edges.end());
    auto normal = [&](uint32_t t) {
        const glm::uvec3& f = m.triangles[t];
        const glm::dvec3 a(m.points[f.x]), b(m.points[f.y]), c(m.points[f.z]);
        return glm::cross(b - a, c - a);
    };
    const double tanCap = std::tan(80.0 * M_PI / 180.0);
    double sum = 0.0;
    for (size_t i = 0; i < edges.size();) {
        size_t j = i;
        while (j < edges.size() && edges[j].first == edges[i].first) ++j;
        if (j - i == 2) {
            const glm::dvec3 n0 = normal(edges[i].second), n1 = normal(edges[i + 1].second);
            const double psi = std::atan2(glm::length(glm::cross(n0, n1)), glm::dot(n0, n1));  // 0 where one is degenerate
            const glm::dvec3 a(m.points[edges[i].first >> 32]), b(m.points[edges[i].first & 0xffffffffu]);
            sum += glm::length(b - a) * (psi + 2.0 * std::min(std::tan(0.5 * psi), tanCap));
        }
        i = j;
    }
    return sum;
}

// The volume inside a level set (distances in world units, voxel size h): each voxel counts the fraction
// clamp(1/2 - phi / h, 0, 1) of itself, which is 0 or 1 for every voxel whose cube the surface misses.
double insideVolume(const FloatGrid& g)
{
    const double h = g.voxelSize()[0];
    double count = 0.0;
    for (auto it = g.tree().cbeginValueAll(); it; ++it) {
        double f = std::clamp(0.5 - double(*it) / h, 0.0, 1.0);
        if (f > 0.0) count += f * double(it.getVoxelCount());
    }
    return count * h * h * h;
}

FloatGrid::Ptr gridFromMesh(const TriMesh& m, const InputOptions& o, ConvertReport& rep, const std::string& path)
{
    glm::vec3 lo(1e30f), hi(-1e30f);
    for (const glm::vec3& p : m.points) {
        lo = glm::min(lo, p);
        hi = glm::max(hi, p);
    }
    double diag = glm::length(glm::dvec3(hi - lo));
    double vs = o.voxelSize > 0 ? o.voxelSize : diag / 256.0;
    if (!(vs > 0)) throw IoError(path + ": the mesh has no extent");
    if (diag / vs > 1e5) throw UsageError("convert: --voxel-size " + std::to_string(vs) + " gives over 100000 voxels across the mesh");
    double volume = 0, area = 0;
    enclosedVolume(m, volume, area);
    // The narrow band is 2 x half-width voxels thick over the surface (the estimate matched the Stanford
    // bunny's 9.2M band voxels at voxel size 0.0025); the conversion peaks at about 40 bytes per band voxel
    // (distances, closest-triangle indices, partly filled leaves: 1.45 GB for 36.9M), so 48 are counted.
    checkFits(area / (vs * vs) * 2.0 * o.halfWidth, 48.0, vs, 2.0, "the mesh's narrow band");
    const size_t bad = badEdges(m);
    if (bad)
        rep.notes.push_back("warning: " + path + ": the mesh is open or non-manifold (" + std::to_string(bad) +
                            " edges not shared by exactly two triangles); inside decided by the generalized winding number "
                            "(|w| >= 1/2, holes capped where w crosses 1/2), not checked against a volume");
    if (m.degenerate)
        rep.notes.push_back("note: " + path + ": " + std::to_string(m.degenerate) + " triangles with a repeated corner dropped");
    rep.triangles = m.triangles.size();
    // OpenVDB's sign flood fill needs a closed surface: through a hole the outside's sign runs inside (and
    // how much depends on the voxel size). Closed meshes keep it: it is exact for them and faster.
    if (bad) {
        FloatGrid::Ptr grid = windingLevelSet(m, vs, o.halfWidth);
        if (o.fog) openvdb::tools::sdfToFogVolume(*grid);
        return grid;
    }
    auto xf = openvdb::math::Transform::createLinearTransform(vs);
    std::vector<openvdb::Vec3s> pts;
    pts.reserve(m.points.size());
    for (const glm::vec3& p : m.points) pts.emplace_back(p.x, p.y, p.z);  // world space: meshToLevelSet maps them
    std::vector<openvdb::Vec3I> tris;
    tris.reserve(m.triangles.size());
    for (const glm::uvec3& t : m.triangles) tris.emplace_back(t.x, t.y, t.z);
    FloatGrid::Ptr grid = openvdb::tools::meshToLevelSet<FloatGrid>(*xf, pts, tris, float(o.halfWidth));
    // A closed mesh's level set must enclose the mesh's own volume. insideVolume counts the ramp
    // clamp(1/2 - phi / h, 0, 1), whose excess outside a plane equals its shortfall inside; what separates
    // the two is the lattice sampling the ramp's kinks, and bends.
    // - A plane with normal (p, q, r) in lowest integers meets the voxel centres in layers h / |(p, q, r)|
    //   apart, and is off by at most that spacing squared / 8h per unit area: 0 when axis-aligned, h / 16 at
    //   most (a face diagonal, (1, 1, 0)), 0 on average over positions.
    // - An edge of length L whose normals turn by psi: offset surfaces at distance s gain s L psi of area
    //   outside (rounded) and lose 2 s L tan(psi / 2) inside (mitred), and the ramp's first moment over each
    //   half voxel is h^2 / 48, so the edge adds L h^2 (psi + 2 tan(psi / 2)) / 48 on average (a smooth
    //   surface: h^2 / 24 x its integrated mean curvature), h^2 / 4 per unit length for a right angle
    //   through voxel centres.
    // The bound is h A / 16 + h^2 / 8 x the edge sum with psi unsigned (edgeBending), plus float rounding
    // of index-space positions (8 ulp of the largest index coordinate, over the area). Measured, |grid -
    // mesh| over it: rotated cubes, spheres, the Stanford bunny and dragon at 3 to 500 voxels across
    // 0.005..0.14; an octahedron, a tetrahedron, a 45-degree prism, a slab and a cube with corners, edges or
    // faces on voxel centres up to 0.41 (2 voxels across). A missing or doubled piece is far more.
    double largest = 0.0;
    for (const glm::vec3& p : m.points) largest = std::max({largest, std::abs(p.x / vs), std::abs(p.y / vs), std::abs(p.z / vs)});
    rep.meshVolume = volume;
    rep.gridVolume = insideVolume(*grid);
    rep.volumeBound = vs * area / 16.0 + vs * vs / 8.0 * edgeBending(m) + 8.0 * 0x1p-24 * largest * vs * area;
    if (std::abs(rep.gridVolume - volume) > rep.volumeBound && o.checkVolume) {
        char b[768];
        std::snprintf(b, sizeof b,
                      "%s: the conversion encloses %.6g but the mesh encloses %.6g (cubic world units); at voxel size %g "
                      "they may differ by %.3g at most, so the result is wrong and nothing was written. The mesh may "
                      "intersect itself or have pieces facing opposite ways: repair it, or try another --voxel-size "
                      "(--no-volume-check writes it anyway)",
                      path.c_str(), rep.gridVolume, volume, vs, rep.volumeBound);
        throw IoError(b);
    }
    if (o.fog) openvdb::tools::sdfToFogVolume(*grid);  // interior 1, a linear ramp across the inner band
    return grid;
}

FloatGrid::Ptr gridFromVdb(const std::string& path, const std::string& gridName, const InputOptions& o, ConvertReport& rep)
{
    openvdb::GridPtrVecPtr grids = readGridsChecked(path);
    std::vector<std::string> notes;
    FloatGrid::Ptr g = asDensityGrid(chooseDensityGrid(*grids, gridName, path, &notes), path, o, notes);
    for (const std::string& n : notes) rep.notes.push_back("note: " + path + ": " + n);
    return g;
}

FloatGrid::Ptr gridFromNanoVdb(const std::string& path, const std::string& name)
{
    struct stat st{};
    if (stat(path.c_str(), &st) != 0) throw IoError(path + ": no such file");
    nanovdb::GridHandle<> handle;
    try {
        size_t index = 0;
        handle = name.empty() ? nanovdb::io::readGrid(path) : gridIndex(name, index) ? nanovdb::io::readGrid(path, uint64_t(index)) : nanovdb::io::readGrid(path, name);
    } catch (const std::exception& e) {
        throw IoError(path + ": cannot read as a NanoVDB file: " + std::string(e.what()));
    }
    if (!handle) throw IoError(path + (name.empty() ? ": holds no grid" : ": no grid named '" + name + "'"));
    const nanovdb::NanoGrid<float>* g = handle.grid<float>();
    if (!g) throw IoError(path + ": the NanoVDB grid is not a float grid");
    // NanoVDB grids are flat buffers of offsets: check them (and the checksum) before walking them.
    if (!nanovdb::isValid(*g, /*detailed=*/true)) throw IoError(path + ": corrupt NanoVDB grid (it fails NanoVDB's own validation)");
    auto base = nanovdb::nanoToOpenVDB(*g);
    auto f = openvdb::gridPtrCast<FloatGrid>(base);
    if (!f) throw IoError(path + ": the NanoVDB grid did not convert to a float grid");
    // NanoVDB 32.4's nanoToOpenVDB transposes the rotation (its map holds world = mMatD * index, row-major,
    // and it transposes that once more): the transform is taken from the map itself. OpenVDB multiplies
    // row vectors, so its matrix is mMatD's transpose with the translation in the last row.
    const nanovdb::Map& map = g->map();
    openvdb::Mat4d m = openvdb::Mat4d::identity();
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) m(c, r) = map.mMatD[3 * r + c];
        m(3, r) = map.mVecD[r];
    }
    f->setTransform(openvdb::math::Transform::createLinearTransform(m));
    return f;
}

DenseGrid readDense(const std::string& in, const std::string& format, const InputOptions& o, const std::vector<std::string>& more = {})
{
    if (format == "nifti") return readNifti(in);
    if (format == "nrrd") return readNrrd(in);
    if (format == "mrc") return readMrc(in);
    if (format == "metaimage") return readMetaImage(in);
    if (format == "vtk") return readVtkLegacy(in);
    if (format == "vti") return readVtkXml(in);
    if (format == "cube") return readCube(in);
    if (format == "dicom") {
        std::vector<std::string> paths{in};
        paths.insert(paths.end(), more.begin(), more.end());
        return readDicom(paths, o.series);
    }
    return readRaw(in, o);
}

// Any input as a float grid named for what it is, with its placement; notes in `rep`.
FloatGrid::Ptr readInput(const std::string& in, const std::string& gridName, const InputOptions& o, ConvertReport& rep,
                         const std::vector<std::string>& more = {})
{
    rep.inputFormat = inputFormat(in, o.from);
    const std::string& f = rep.inputFormat;
    FloatGrid::Ptr grid;
    try {
        if (f == "vdb" || f == "nvdb") return f == "vdb" ? gridFromVdb(in, gridName, o, rep) : gridFromNanoVdb(in, gridName);
        if (f == "mesh") {
            grid = gridFromMesh(readMesh(in), o, rep, in);
            grid->setName(o.fog ? "density" : "surface");
            return grid;
        }
        DenseGrid d = readDense(in, f, o, more);
        rep.inputVoxels = d.values.size();
        rep.notes.insert(rep.notes.end(), d.notes.begin(), d.notes.end());
        if ((d.nan || d.infinite) && !o.keepNaN)
            throw IoError(in + ": " + std::to_string(d.nan) + " NaN and " + std::to_string(d.infinite) +
                          " infinite values (--keep-nan keeps them)");
        grid = gridFromDense(d, in);
        grid->setName("density");
        return grid;
    } catch (const openvdb::Exception& e) {
        throw IoError(in + ": " + std::string(e.what()));
    }
}

void describe(const FloatGrid& g, ConvertReport& r)
{
    r.activeVoxels = size_t(g.activeVoxelCount());
    r.leaves = g.tree().leafCount();
    openvdb::CoordBBox box = g.evalActiveVoxelBoundingBox();
    bool first = true;
    for (auto it = g.cbeginValueOn(); it; ++it) {
        double v = *it;
        if (first || v < r.valueMin) r.valueMin = v;
        if (first || v > r.valueMax) r.valueMax = v;
        first = false;
    }
    openvdb::Vec3d vs = g.voxelSize();
    for (int k = 0; k < 3; ++k) r.voxelSize[k] = vs[k];
    if (box.empty()) return;
    openvdb::BBoxd wb = g.transform().indexToWorld(openvdb::BBoxd(box.min().asVec3d() - 0.5, box.max().asVec3d() + 0.5));
    for (int k = 0; k < 3; ++k) {
        r.bboxMin[k] = box.min()[k];
        r.bboxMax[k] = box.max()[k];
        r.worldMin[k] = wb.min()[k];
        r.worldMax[k] = wb.max()[k];
    }
}

std::string statsLine(const FloatGrid& g)
{
    ConvertReport r;
    describe(g, r);
    char b[512];
    std::snprintf(b, sizeof b,
                  "stats: %zu active voxels in %zu leaves, index box [%d, %d, %d] .. [%d, %d, %d], world box [%g, %g, %g] .. "
                  "[%g, %g, %g], voxel %g x %g x %g, values %g .. %g, %.1f MiB",
                  r.activeVoxels, r.leaves, r.bboxMin[0], r.bboxMin[1], r.bboxMin[2], r.bboxMax[0], r.bboxMax[1], r.bboxMax[2],
                  r.worldMin[0], r.worldMin[1], r.worldMin[2], r.worldMax[0], r.worldMax[1], r.worldMax[2], r.voxelSize[0],
                  r.voxelSize[1], r.voxelSize[2], r.valueMin, r.valueMax, double(g.memUsage()) / 1048576.0);
    return b;
}

FloatGrid::Ptr apply(FloatGrid::Ptr grid, const ConvertOp& op, ConvertReport& rep)
{
    using K = ConvertOp::Kind;
    const float bg = grid->background();
    switch (op.kind) {
    case K::Threshold:
        for (auto it = grid->beginValueOn(); it; ++it)
            if (*it <= op.v[0]) {
                it.setValue(bg);
                it.setValueOff();
            }
        openvdb::tools::pruneInactive(grid->tree());
        return grid;
    case K::Window: {
        const double lo = op.v[0], hi = op.v[1];
        for (auto it = grid->beginValueOn(); it; ++it)
            it.setValue(float(std::clamp((double(*it) - lo) / (hi - lo), 0.0, 1.0)));
        // The result is a density in [0, 1]: what was empty (the background) stays empty, 0.
        if (bg != 0.f) openvdb::tools::changeBackground(grid->tree(), 0.f);
        if (grid->getGridClass() == openvdb::GRID_UNKNOWN) grid->setGridClass(openvdb::GRID_FOG_VOLUME);
        return grid;
    }
    case K::Clip: {
        openvdb::BBoxd box(openvdb::Vec3d(op.v[0], op.v[1], op.v[2]), openvdb::Vec3d(op.v[3], op.v[4], op.v[5]));
        FloatGrid::Ptr out = openvdb::tools::clip(*grid, box, true);
        out->setName(grid->getName());
        return out;
    }
    case K::Resample: {
        const double from = grid->voxelSize()[0] * grid->voxelSize()[1] * grid->voxelSize()[2];
        // A float per active voxel in leaves about half full, and the source grid kept meanwhile.
        checkFits(double(grid->activeVoxelCount()) * from / std::pow(op.v[0], 3.0), 8.0, op.v[0], 3.0, "--resample");
        FloatGrid::Ptr out = FloatGrid::create(bg);
        out->setTransform(openvdb::math::Transform::createLinearTransform(op.v[0]));
        out->setGridClass(grid->getGridClass());
        openvdb::tools::resampleToMatch<openvdb::tools::BoxSampler>(*grid, *out);
        out->setName(grid->getName());
        return out;
    }
    case K::Prune:
        openvdb::tools::prune(grid->tree());
        return grid;
    case K::SetBackground:
        openvdb::tools::changeBackground(grid->tree(), float(op.v[0]));  // inactive values equal to the old one too
        return grid;
    case K::Stats:
        rep.notes.push_back(statsLine(*grid));
        return grid;
    }
    return grid;
}

void writeOutput(FloatGrid::Ptr grid, const std::string& out, const ConvertOptions& o)
{
    const std::string ext = lower(out.substr(out.rfind('.') + 1));
    size_t slash = out.rfind('/');
    std::string dir = slash == std::string::npos ? "." : out.substr(0, slash);
    std::string tmp = dir + "/." + out.substr(slash == std::string::npos ? 0 : slash + 1) + ".tmp" + std::to_string(getpid());
    try {
        if (ext == "vdb") {
            uint32_t c = o.compression == "none" ? openvdb::io::COMPRESS_NONE
                         : o.compression == "zip" ? openvdb::io::COMPRESS_ZIP | openvdb::io::COMPRESS_ACTIVE_MASK
                                                  : openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK;
            grid->setSaveFloatAsHalf(o.half);
            openvdb::io::File f(tmp);
            f.setCompression(c);
            f.write({grid});
            f.close();
        } else {
            if (o.half) throw UsageError("convert: --half is for .vdb output");
            nanovdb::io::Codec codec = o.compression == "none" ? nanovdb::io::Codec::NONE
                                       : o.compression == "zip" ? nanovdb::io::Codec::ZIP
                                                                : nanovdb::io::Codec::BLOSC;
            // A full checksum, so that a reader (brume's included) can tell any corrupted byte.
            auto handle = nanovdb::openToNanoVDB(*grid, nanovdb::StatsMode::Default, nanovdb::ChecksumMode::Full);
            nanovdb::io::writeGrid(tmp, handle, codec);
        }
        struct stat st{};
        if (stat(tmp.c_str(), &st) != 0 || st.st_size == 0) throw IoError(out + ": the write failed");
        if (std::rename(tmp.c_str(), out.c_str()) != 0) throw IoError(out + ": cannot move the finished file into place");
    } catch (const Error&) {
        std::remove(tmp.c_str());
        throw;
    } catch (const std::exception& e) {
        std::remove(tmp.c_str());
        throw IoError(out + ": cannot write: " + std::string(e.what()));
    }
}

} // namespace

std::string inputFormat(const std::string& path, const std::string& from)
{
    static const char* known[] = {"vdb", "nvdb", "nifti", "nrrd", "mrc", "dicom", "metaimage", "vtk", "vti", "cube", "raw", "mesh"};
    if (!from.empty()) {
        for (const char* k : known)
            if (from == k) return from;
        throw UsageError("--from must be vdb, nvdb, nifti, nrrd, mrc, dicom, metaimage, vtk, vti, cube, raw or mesh, got '" + from + "'");
    }
    struct stat st{};
    if (stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) return "dicom";  // a folder of slices
    const std::string p = lower(path);
    if (endsWith(p, ".vdb")) return "vdb";
    if (endsWith(p, ".nvdb")) return "nvdb";
    for (const char* n : {".nii", ".hdr", ".img"})
        if (endsWith(p, n) || endsWith(p, std::string(n) + ".gz")) return "nifti";
    if (endsWith(p, ".nrrd") || endsWith(p, ".nhdr")) return "nrrd";
    if (endsWith(p, ".mrc") || endsWith(p, ".map") || endsWith(p, ".ccp4") || endsWith(p, ".mrcs")) return "mrc";
    if (endsWith(p, ".dcm") || endsWith(p, ".dicom")) return "dicom";
    if (endsWith(p, ".mhd") || endsWith(p, ".mha")) return "metaimage";
    if (endsWith(p, ".vtk")) return "vtk";
    if (endsWith(p, ".vti")) return "vti";
    if (endsWith(p, ".cube") || endsWith(p, ".cub")) return "cube";
    if (endsWith(p, ".raw") || endsWith(p, ".bin")) return "raw";
    for (const char* m : {".obj", ".ply", ".off", ".stl"})
        if (endsWith(p, m) || endsWith(p, std::string(m) + ".gz")) return "mesh";
    FileKind kind = sniffFile(path);
    if (!kind.format.empty()) return kind.format;
    if (!kind.what.empty()) throw UsageError(path + ": it is " + kind.what + ", which brume does not read");
    throw UsageError("cannot tell the format of '" + path + "' from its extension or its content (use --from)");
}

std::vector<std::string> describeInput(const std::string& in, const ConvertOptions& o)
{
    initOpenVdb();
    const std::string f = inputFormat(in, o.input.from);
    std::vector<std::string> lines;
    char b[512];
    if (f == "vdb") throw UsageError("info: .vdb files are described by brume info itself");
    if (f == "nvdb") {
        FloatGrid::Ptr g = gridFromNanoVdb(in, o.grid);
        lines.push_back(in + ": NanoVDB float grid '" + g->getName() + "'");
        lines.push_back("  " + statsLine(*g).substr(7));
        return lines;
    }
    if (f == "mesh") {
        TriMesh m = readMesh(in);
        glm::vec3 lo(1e30f), hi(-1e30f);
        for (const glm::vec3& p : m.points) {
            lo = glm::min(lo, p);
            hi = glm::max(hi, p);
        }
        const size_t bad = badEdges(m);
        double volume = 0, area = 0;
        enclosedVolume(m, volume, area);
        std::snprintf(b, sizeof b, "%s: mesh, %zu vertices (welded), %zu triangles, bounds [%g, %g, %g] .. [%g, %g, %g], %zu open or non-manifold edges",
                      in.c_str(), m.points.size(), m.triangles.size(), lo.x, lo.y, lo.z, hi.x, hi.y, hi.z, bad);
        lines.push_back(b);
        if (bad) std::snprintf(b, sizeof b, "  surface area %.6g; open or non-manifold: no volume of its own, its inside is where the generalized winding number is at least 1/2", area);
        else std::snprintf(b, sizeof b, "  surface area %.6g; closed, enclosing a volume of %.6g", area, volume);
        lines.push_back(b);
        if (m.degenerate) lines.push_back("  " + std::to_string(m.degenerate) + " triangles with a repeated corner dropped");
        return lines;
    }
    if (f == "dicom" && o.input.series.empty()) {
        std::vector<std::string> paths{in};
        paths.insert(paths.end(), o.moreInputs.begin(), o.moreInputs.end());
        std::vector<std::string> series = listDicomSeries(paths);
        if (series.size() > 1) {
            lines.push_back(in + ": DICOM, " + std::to_string(series.size()) + " series (--series UID picks one):");
            for (const std::string& sr : series) lines.push_back("  series " + sr);
            return lines;
        }
    }
    DenseGrid d = readDense(in, f, o.input, o.moreInputs);
    double lo = 1e300, hi = -1e300;
    size_t zeros = 0;
    for (float v : d.values) {
        if (!std::isfinite(v)) continue;
        lo = std::min(lo, double(v));
        hi = std::max(hi, double(v));
        zeros += v == 0.f;
    }
    std::snprintf(b, sizeof b, "%s: %s, %lld x %lld x %lld voxels, values %g .. %g, %zu zero, %zu NaN, %zu infinite", in.c_str(),
                  f.c_str(), (long long)d.n[0], (long long)d.n[1], (long long)d.n[2], lo, hi, zeros, d.nan, d.infinite);
    lines.push_back(b);
    const glm::dmat4& m = d.worldFromIndex;
    for (int r = 0; r < 3; ++r) {
        std::snprintf(b, sizeof b, "  world %c = %.9g i %+.9g j %+.9g k %+.9g", "xyz"[r], m[0][r], m[1][r], m[2][r], m[3][r]);
        lines.push_back(b);
    }
    glm::dvec3 wlo(1e300), whi(-1e300);
    for (int c = 0; c < 8; ++c) {
        glm::dvec4 p = m * glm::dvec4((c & 1) ? double(d.n[0] - 1) : 0.0, (c & 2) ? double(d.n[1] - 1) : 0.0, (c & 4) ? double(d.n[2] - 1) : 0.0, 1.0);
        wlo = glm::min(wlo, glm::dvec3(p));
        whi = glm::max(whi, glm::dvec3(p));
    }
    std::snprintf(b, sizeof b, "  voxel centres span [%g, %g, %g] .. [%g, %g, %g]; voxel edges %g, %g, %g", wlo.x, wlo.y, wlo.z, whi.x, whi.y,
                  whi.z, glm::length(glm::dvec3(m[0])), glm::length(glm::dvec3(m[1])), glm::length(glm::dvec3(m[2])));
    lines.push_back(b);
    lines.insert(lines.end(), d.about.begin(), d.about.end());
    for (const std::string& n : d.notes) lines.push_back("  " + n);
    return lines;
}

ConvertReport convertFile(const std::string& in, const std::string& out, const ConvertOptions& o)
{
    initOpenVdb();
    ConvertReport rep;
    const std::string outExt = lower(out.substr(out.rfind('.') == std::string::npos ? out.size() : out.rfind('.') + 1));
    if (outExt != "vdb" && outExt != "nvdb") throw UsageError("convert: the output must be .vdb or .nvdb, got '" + out + "'");
    if (o.compression != "blosc" && o.compression != "zip" && o.compression != "none")
        throw UsageError("convert: --compression must be blosc, zip or none");
    if (!o.moreInputs.empty() && inputFormat(in, o.input.from) != "dicom")
        throw UsageError("convert: several inputs are the slices of one DICOM series; " + in + " is not DICOM");
    FloatGrid::Ptr grid = readInput(in, o.grid, o.input, rep, o.moreInputs);
    if (!o.name.empty()) grid->setName(o.name);
    for (const ConvertOp& op : o.ops) grid = apply(grid, op, rep);
    if (grid->background() < 0.f && grid->getGridClass() != openvdb::GRID_LEVEL_SET)
        rep.notes.push_back("note: " + in + ": values below 0 kept (down to " + std::to_string(grid->background()) +
                            "): that minimum is the grid's background, its empty value outside the data");
    describe(*grid, rep);
    writeOutput(grid, out, o);
    return rep;
}

} // namespace brume

namespace brume {

void readTriangleMesh(const std::string& path, std::vector<glm::dvec3>& points, std::vector<glm::uvec3>& triangles)
{
    const TriMesh m = readMesh(path);
    points.assign(m.points.begin(), m.points.end());
    triangles = m.triangles;
}

Volume readVolume(const std::string& path, const std::string& gridName, const InputOptions& how)
{
    initOpenVdb();
    if (inputFormat(path, how.from) == "vdb") return loadVolume(path, gridName, how);
    ConvertReport rep;
    const auto start = std::chrono::steady_clock::now();
    FloatGrid::Ptr grid = readInput(path, gridName, how, rep);
    const auto read = std::chrono::steady_clock::now();
    Volume vol = volumeFromGrid(*grid, path, how.keepNegative);
    vol.notes.insert(vol.notes.begin(), rep.notes.begin(), rep.notes.end());
    vol.loadTimes.read = std::chrono::duration<double>(read - start).count();
    vol.loadTimes.build = std::chrono::duration<double>(std::chrono::steady_clock::now() - read).count();
    return vol;
}

} // namespace brume
