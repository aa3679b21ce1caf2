// brume convert against the formats' specifications: small files written here with known, non-trivial
// placements (rotation, anisotropic spacing, origin offset), converted, and each voxel looked up where the
// specification puts it; round trips through .vdb, .nvdb and raw arrays; meshes to level sets and fog.
#include "brume/convert/convert.h"
#include "brume/core/error.h"
#include "brume/render/renderer.h"
#include "brume/render/reslice.h"
#include "brume/volume/builder.h"
#include "brume/volume/volume.h"
#include "test_files.h"
#include "../../src/convert/winding.h"

#include <gtest/gtest.h>
#include <nifti/nifti1.h>
#include <nifti/nifti2.h>
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/Diagnostics.h>
#include <zlib.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <random>
#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <string>
#include <unistd.h>
#include <vector>

using namespace brume;
using namespace brume::testfiles;

namespace {

openvdb::FloatGrid::Ptr readGrid(const std::string& path)
{
    openvdb::initialize();
    openvdb::io::File f(path);
    f.open();
    auto g = openvdb::gridPtrCast<openvdb::FloatGrid>(f.readGrid(f.beginName().gridName()));
    f.close();
    return g;
}

// Every voxel of the pattern lies at worldFromIndex * (i, j, k, 1) and has its value (tolerance: the
// matrices are computed in double from the same numbers the file holds; 1e-9 world units).
void expectPlaced(const std::string& vdb, const glm::dmat4& worldFromIndex, float scale = 1.f, float offset = 0.f, double tol = 1e-9)
{
    auto g = readGrid(vdb);
    ASSERT_TRUE(g);
    EXPECT_EQ(g->activeVoxelCount(), openvdb::Index64(NX * NY * NZ));
    auto acc = g->getConstAccessor();
    for (int k = 0; k < NZ; ++k)
        for (int j = 0; j < NY; ++j)
            for (int i = 0; i < NX; ++i) {
                glm::dvec4 w = worldFromIndex * glm::dvec4(i, j, k, 1.0);
                openvdb::Vec3d got = g->transform().indexToWorld(openvdb::Vec3d(i, j, k));
                for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c], w[c], tol) << i << " " << j << " " << k;
                // And the other way: the world position finds the voxel.
                openvdb::Coord ijk = g->transform().worldToIndexCellCentered(openvdb::Vec3d(w.x, w.y, w.z));
                EXPECT_EQ(acc.getValue(ijk), pattern(i, j, k) * scale + offset);
            }
}

// A placement in LPS (DICOM's, ITK's, a NRRD's left-posterior-superior space) as brume's world, RAS: x
// and y negated (dense.h's toRas).
glm::dmat4 lpsToRas(glm::dmat4 m)
{
    for (int c = 0; c < 4; ++c) {
        m[c][0] = -m[c][0];
        m[c][1] = -m[c][1];
    }
    return m;
}

ConvertOptions quiet()
{
    ConvertOptions o;
    o.quiet = true;
    return o;
}

} // namespace

TEST(Convert, NiftiSformPlacesEveryVoxel)
{
    TempDir d;
    nifti_1_header h = niftiHeader(DT_FLOAT32, 32);
    // sform: rotation by 30 degrees about z, anisotropic spacing, an origin offset; a different qform that
    // must lose (the sform wins where sform_code > 0).
    double c = std::cos(M_PI / 6), s = std::sin(M_PI / 6);
    float rows[3][4] = {{float(0.7 * c), float(-1.3 * s), 0.f, 10.f}, {float(0.7 * s), float(1.3 * c), 0.f, -20.f}, {0.f, 0.f, 2.1f, 5.5f}};
    std::memcpy(h.srow_x, rows[0], sizeof rows[0]);
    std::memcpy(h.srow_y, rows[1], sizeof rows[1]);
    std::memcpy(h.srow_z, rows[2], sizeof rows[2]);
    h.sform_code = 1;
    h.qform_code = 1;
    h.qoffset_x = 99.f;
    std::vector<float> data = patternData();
    writeNifti(d / "a.nii", h, data.data(), data.size() * 4);
    convertFile(d / "a.nii", d / "a.vdb", quiet());
    glm::dmat4 m(1.0);
    for (int r = 0; r < 3; ++r)
        for (int col = 0; col < 4; ++col) m[col][r] = double(rows[r][col]);
    expectPlaced(d / "a.vdb", m);
}

// brume slice's resampling of a NIfTI read as render reads it: the sform places voxel (i, j, k) at
// (10 + 0.7 i, -20 + 0.7 j, 5.5 + 2.1 k); the slice at the world z of k = 3 with the nearest filter and the
// default pixel (0.7, the smallest voxel side) has a pixel on every voxel of that plane, in the header's
// placement, shown radiologically (the world is RAS; the patient's left, -x, on the image's right): pixel
// (i, j) at world (10 + 0.7 (NX - 1 - i), -20 + 0.7 (NY - 1 - j)), holding the file's value there.
TEST(Convert, NiftiSliceIsTheVoxelsItPassesThrough)
{
    TempDir d;
    nifti_1_header h = niftiHeader(DT_FLOAT32, 32);
    h.pixdim[2] = 0.7f;
    const float rows[3][4] = {{0.7f, 0.f, 0.f, 10.f}, {0.f, 0.7f, 0.f, -20.f}, {0.f, 0.f, 2.1f, 5.5f}};
    std::memcpy(h.srow_x, rows[0], sizeof rows[0]);
    std::memcpy(h.srow_y, rows[1], sizeof rows[1]);
    std::memcpy(h.srow_z, rows[2], sizeof rows[2]);
    h.sform_code = 1;
    std::vector<float> data = patternData();
    writeNifti(d / "s.nii", h, data.data(), data.size() * 4);
    const Volume vol = readVolume(d / "s.nii", "", InputOptions{});
    const int k = 3;
    const SliceView s = axisView(vol, 2, 5.5 + 2.1 * k, 0.0);
    ASSERT_EQ(s.width, NX);
    ASSERT_EQ(s.height, NY);
    const std::vector<float> v = resample(vol, Filter::Nearest, s);
    for (int j = 0; j < NY; ++j)
        for (int i = 0; i < NX; ++i) {
            const glm::dvec3 x = s.centre + ((i + 0.5) - 0.5 * s.width) * s.pixel * s.u + (0.5 * s.height - (j + 0.5)) * s.pixel * s.v;
            EXPECT_NEAR(x.x, 10 + 0.7 * (NX - 1 - i), 1e-5);
            EXPECT_NEAR(x.y, -20 + 0.7 * (NY - 1 - j), 1e-5);
            EXPECT_EQ(v[size_t(j) * NX + size_t(i)], pattern(NX - 1 - i, NY - 1 - j, k)) << i << " " << j;
        }
}

// A scan with values below 0 (CT-like, -1000 up), read as render reads it for a transfer function: stored
// as value + 1000 (its minimum is empty space), the offset kept; a slice shows the true values (nearest,
// every voxel, the minimum's voxels included); and a frame through a transfer function in true values
// equals the frame of a grid built with the shifted values through the shifted function (1e-6).
TEST(Convert, ValuesBelowZeroAreStoredShiftedAndReadAsThemselves)
{
    TempDir d;
    nifti_1_header h = niftiHeader(DT_FLOAT32, 32);
    h.pixdim[1] = h.pixdim[2] = h.pixdim[3] = 1.f;
    std::vector<float> data;
    for (int k = 0; k < NZ; ++k)
        for (int j = 0; j < NY; ++j)
            for (int i = 0; i < NX; ++i) data.push_back(float(-1000 + 60 * (i + NX * j + NX * NY * k)));
    writeNifti(d / "ct.nii", h, data.data(), data.size() * 4);
    InputOptions how;
    how.keepNegative = true;
    const Volume vol = readVolume(d / "ct.nii", "", how);
    EXPECT_EQ(vol.valueOffset, -1000.0);
    EXPECT_EQ(vol.tree.valueAt({0, 0, 0}), 0.f);  // the minimum: empty
    EXPECT_EQ(vol.tree.valueAt({1, 0, 0}), 60.f);
    EXPECT_EQ(vol.sanitized.negative, 0u);
    const Volume clipped = readVolume(d / "ct.nii", "", InputOptions{});  // density rendering: as before
    EXPECT_EQ(clipped.valueOffset, 0.0);
    EXPECT_GT(clipped.sanitized.negative, 0u);
    for (int k = 0; k < NZ; ++k) {
        const SliceView s = axisView(vol, 2, double(k), 0.0);
        std::vector<float> v = resample(vol, Filter::Nearest, s);
        ASSERT_EQ(s.width, NX);
        for (int j = 0; j < NY; ++j)
            for (int i = 0; i < NX; ++i)
                EXPECT_EQ(float(v[size_t(j) * NX + size_t(i)] + vol.valueOffset),
                          data[size_t((NX - 1 - i) + NX * (NY - 1 - j) + NX * NY * k)]);  // radiological: x mirrored
    }
    GridBuilder b(1.0);
    for (int k = 0; k < NZ; ++k)
        for (int j = 0; j < NY; ++j)
            for (int i = 0; i < NX; ++i)
                if (data[size_t(i + NX * j + NX * NY * k)] > -1000.f) b.setVoxel({i, j, k}, data[size_t(i + NX * j + NX * NY * k)] + 1000.f);
    const Volume byHand = b.build();
    MediumDesc real, shifted;
    real.transfer = parseTransferFunction("-900:0.2,0.3,1,0;-200:0.9,0.5,0.2,0.05;800:1,1,1,0.3", "test");
    shifted.transfer = parseTransferFunction("100:0.2,0.3,1,0;800:0.9,0.5,0.2,0.05;1800:1,1,1,0.3", "test");
    Camera cam;
    cam.type = CameraType::Orthographic;
    cam.eye = {1.5, 1.0, -10};
    cam.lookAt = {1.5, 1.0, 0};
    cam.orthoWidth = 5;
    cam.width = 10;
    cam.height = 8;
    cam.prepare();
    IntegratorDesc integ;
    RenderStats st;
    const Image a = renderFrame(cam, LoadedScene::single(&vol, real, {}, integ), FilmDesc{}, {1, false}, st);
    const Image e = renderFrame(cam, LoadedScene::single(&byHand, shifted, {}, integ), FilmDesc{}, {1, false}, st);
    double most = 0;
    for (size_t i = 0; i < a.rgba.size(); ++i) {
        EXPECT_NEAR(a.rgba[i], e.rgba[i], 1e-6) << i;
        most = std::max(most, double(a.rgba[i]));
    }
    EXPECT_GT(most, 0.1);
}

TEST(Convert, NiftiQformAndScaling)
{
    TempDir d;
    nifti_1_header h = niftiHeader(DT_INT16, 16);
    // qform only: quaternion (b, c, d) for 90 degrees about x, qfac -1 (pixdim[0]), offset.
    h.qform_code = 1;
    h.quatern_b = float(std::sqrt(0.5));
    h.quatern_c = 0.f;
    h.quatern_d = 0.f;
    h.pixdim[0] = -1.f;
    h.qoffset_x = 1.5f;
    h.qoffset_y = -2.f;
    h.qoffset_z = 3.f;
    h.scl_slope = 0.5f;
    h.scl_inter = 3.f;
    std::vector<int16_t> data;
    for (float v : patternData()) data.push_back(int16_t(v));
    writeNifti(d / "q.nii", h, data.data(), data.size() * 2);
    convertFile(d / "q.nii", d / "q.vdb", quiet());
    // nifti1.h: R from the quaternion (a = sqrt(1 - b^2 - c^2 - d^2)), columns scaled by pixdim, the third
    // by qfac; x = R * (i dx, j dy, qfac k dz) + offset.
    double b = h.quatern_b, cq = h.quatern_c, dq = h.quatern_d, a = std::sqrt(std::max(0.0, 1.0 - b * b - cq * cq - dq * dq));
    glm::dmat3 R(a * a + b * b - cq * cq - dq * dq, 2 * (b * cq + a * dq), 2 * (b * dq - a * cq),   // column 0
                 2 * (b * cq - a * dq), a * a + cq * cq - b * b - dq * dq, 2 * (cq * dq + a * b),   // column 1
                 2 * (b * dq + a * cq), 2 * (cq * dq - a * b), a * a + dq * dq - cq * cq - b * b);  // column 2
    glm::dmat4 m(1.0);
    double px[3] = {h.pixdim[1], h.pixdim[2], -1.0 * h.pixdim[3]};
    for (int col = 0; col < 3; ++col) m[col] = glm::dvec4(R[col] * px[col], 0.0);
    m[3] = glm::dvec4(h.qoffset_x, h.qoffset_y, h.qoffset_z, 1.0);
    expectPlaced(d / "q.vdb", m, 0.5f, 3.f);
}

TEST(Convert, NrrdSpaceDirectionsAndOrigin)
{
    TempDir d;
    std::vector<float> data = patternData();
    const std::string header = "NRRD0004\ntype: float\ndimension: 3\nspace: left-posterior-superior\nsizes: 4 3 5\n"
                               "space directions: (0.6,0.1,0) (0,1.2,0.3) (0.2,0,2)\nspace origin: (1,2,3)\n";
    glm::dmat4 m(1.0);
    m[0] = glm::dvec4(0.6, 0.1, 0, 0);
    m[1] = glm::dvec4(0, 1.2, 0.3, 0);
    m[2] = glm::dvec4(0.2, 0, 2, 0);
    m[3] = glm::dvec4(1, 2, 3, 1);
    m = lpsToRas(m);  // the header's space is LPS
    {  // attached, raw
        std::ofstream out(d / "a.nrrd", std::ios::binary);
        out << header << "encoding: raw\nendian: little\n\n";
        out.write(reinterpret_cast<const char*>(data.data()), std::streamsize(data.size() * 4));
    }
    convertFile(d / "a.nrrd", d / "a.vdb", quiet());
    expectPlaced(d / "a.vdb", m);
    {  // detached header, gzip data
        std::ofstream out(d / "b.nhdr");
        out << header << "encoding: gzip\nendian: little\ndata file: b.raw.gz\n";
        gzFile gz = gzopen((d / "b.raw.gz").c_str(), "wb");
        gzwrite(gz, data.data(), unsigned(data.size() * 4));
        gzclose(gz);
    }
    convertFile(d / "b.nhdr", d / "b.vdb", quiet());
    expectPlaced(d / "b.vdb", m);
}

// NRRD data split over several detached files: a numbered pattern (one z slice per file, or two-slice
// files through a sub-dimension) and a LIST, raw and gzip; the pieces must be counted together against
// what the header declares (a guard that counted the header file alone refused all of these).
TEST(Convert, NrrdDataSplitOverFiles)
{
    TempDir d;
    std::vector<float> data = patternData();
    const size_t slice = size_t(NX * NY);
    const std::string head = "NRRD0004\ntype: float\ndimension: 3\nsizes: 4 3 5\nspacings: 0.5 1.5 2\nendian: little\n";
    glm::dmat4 m = glm::scale(glm::dmat4(1.0), glm::dvec3(0.5, 1.5, 2.0));
    auto writePiece = [&](const std::string& name, size_t first, size_t count, bool gzip) {
        if (gzip) {
            gzFile gz = gzopen((d / name).c_str(), "wb");
            gzwrite(gz, data.data() + first, unsigned(count * 4));
            gzclose(gz);
        } else {
            writeBytes(d / name, data.data() + first, count * 4);
        }
    };
    for (bool gzip : {false, true}) {
        const std::string enc = gzip ? "encoding: gzip\n" : "encoding: raw\n", ext = gzip ? ".raw.gz" : ".raw";
        {  // one slice per file, numbered 1..5
            char name[64];
            for (int k = 0; k < NZ; ++k) {
                std::snprintf(name, sizeof name, "s%s.%03d%s", gzip ? "g" : "r", k + 1, ext.c_str());
                writePiece(name, size_t(k) * slice, slice, gzip);
            }
            std::ofstream h(d / "pattern.nhdr");
            h << head << enc << "data file: s" << (gzip ? "g" : "r") << ".%03d" << ext << " 1 5 1\n";
        }
        convertFile(d / "pattern.nhdr", d / "pattern.vdb", quiet());
        expectPlaced(d / "pattern.vdb", m);
        {  // a LIST of files, one slice each, in an order their names do not give
            std::ofstream h(d / "list.nhdr");
            h << head << enc << "data file: LIST\n";
            for (int k = 0; k < NZ; ++k) {
                std::string name = "list" + std::to_string((k * 3) % NZ) + ext;
                writePiece(name, size_t(k) * slice, slice, gzip);
                h << name << "\n";
            }
        }
        convertFile(d / "list.nhdr", d / "list.vdb", quiet());
        expectPlaced(d / "list.vdb", m);
        {  // five slices by a pattern with a sub-dimension of 2 (one 2-D slice per file), counting down
            char name[64];
            for (int k = 0; k < NZ; ++k) {
                std::snprintf(name, sizeof name, "d%s%d%s", gzip ? "g" : "r", 10 - 2 * k, ext.c_str());
                writePiece(name, size_t(k) * slice, slice, gzip);
            }
            std::ofstream h(d / "down.nhdr");
            h << head << enc << "data file: d" << (gzip ? "g" : "r") << "%d" << ext << " 10 2 -2 2\n";
        }
        convertFile(d / "down.nhdr", d / "down.vdb", quiet());
        expectPlaced(d / "down.vdb", m);
    }
    // Still refused: a header whose pieces together hold less than it declares (here 5 slices of 4 x 3
    // declared as 4 x 3 x 50, ten slices per file through the sub-dimension 3).
    {
        std::ofstream h(d / "short.nhdr");
        h << "NRRD0004\ntype: float\ndimension: 3\nsizes: 4 3 50\nendian: little\nencoding: raw\n"
             "data file: sr.%03d.raw 1 5 1 3\n";
    }
    try {
        convertFile(d / "short.nhdr", d / "short.vdb", quiet());
        FAIL() << "a split NRRD declaring more than its files hold was accepted";
    } catch (const IoError& e) {
        EXPECT_NE(std::string(e.what()).find("more than its 240 bytes of data can hold"), std::string::npos) << e.what();
    }
}

TEST(Convert, MrcOriginCellAndAxisOrder)
{
    TempDir d;
    std::vector<float> data = patternData();
    const int n[3] = {NX, NY, NZ}, zero[3] = {0, 0, 0}, xyz[3] = {1, 2, 3};
    const float cell[6] = {2.4f, 3.0f, 5.5f, 90, 90, 90}, origin[3] = {10, 20, 30};
    auto h = mrcHeader(2, n, zero, xyz, cell, origin);
    h.insert(h.end(), reinterpret_cast<unsigned char*>(data.data()), reinterpret_cast<unsigned char*>(data.data() + data.size()));
    writeBytes(d / "a.mrc", h.data(), h.size());
    convertFile(d / "a.mrc", d / "a.vdb", quiet());
    glm::dmat4 m(1.0);
    m[0][0] = double(2.4f) / 4;
    m[1][1] = double(3.0f) / 3;
    m[2][2] = double(5.5f) / 5;
    m[3] = glm::dvec4(10, 20, 30, 1);
    expectPlaced(d / "a.vdb", m);

    // CCP4 style: no origin, start indices, columns along z, rows along x, sections along y.
    const int start[3] = {2, -1, 3}, zxy[3] = {3, 1, 2};
    const float none[3] = {0, 0, 0};
    auto h2 = mrcHeader(2, n, start, zxy, cell, none);
    h2.insert(h2.end(), reinterpret_cast<unsigned char*>(data.data()), reinterpret_cast<unsigned char*>(data.data() + data.size()));
    writeBytes(d / "b.ccp4", h2.data(), h2.size());
    convertFile(d / "b.ccp4", d / "b.vdb", quiet());
    // Intervals: x (rows) 3, y (sections) 5, z (columns) 4.
    glm::dvec3 step(double(2.4f) / 3, double(3.0f) / 5, double(5.5f) / 4);
    glm::dmat4 p(0.0);
    p[0] = glm::dvec4(0, 0, step.z, 0);  // column index moves along z
    p[1] = glm::dvec4(step.x, 0, 0, 0);  // row index along x
    p[2] = glm::dvec4(0, step.y, 0, 0);  // section index along y
    p[3] = glm::dvec4(-1 * step.x, 3 * step.y, 2 * step.z, 1);
    expectPlaced(d / "b.vdb", p);
}

TEST(Convert, RawArrayRoundTrip)
{
    TempDir d;
    std::vector<unsigned char> bytes;
    for (float v : patternData()) {
        uint16_t u = uint16_t(v);
        bytes.push_back(uint8_t(u >> 8));  // big endian
        bytes.push_back(uint8_t(u & 0xff));
    }
    writeBytes(d / "a.raw", bytes.data(), bytes.size());
    ConvertOptions o = quiet();
    o.input.dims[0] = NX;
    o.input.dims[1] = NY;
    o.input.dims[2] = NZ;
    o.input.type = "u16";
    o.input.bigEndian = true;
    o.input.voxelSize = 0.25;
    convertFile(d / "a.raw", d / "a.vdb", o);
    expectPlaced(d / "a.vdb", glm::scale(glm::dmat4(1.0), glm::dvec3(0.25)));
}

TEST(Convert, VdbAndNanoVdbRoundTripsAreExact)
{
    TempDir d;
    openvdb::initialize();
    auto g = openvdb::FloatGrid::create(0.f);
    g->setName("density");
    g->setTransform(openvdb::math::Transform::createLinearTransform(0.3));
    auto acc = g->getAccessor();
    for (int i = -20; i < 30; ++i)
        for (int j = 0; j < 17; ++j) acc.setValue({i, j, (i * j) % 7}, 0.1f * float(i + j) + 0.001f);
    g->tree().addTile(1, {64, 64, 64}, 0.75f, true);
    openvdb::io::File f(d / "in.vdb");
    f.write({g});
    f.close();
    for (const char* c : {"blosc", "zip", "none"}) {
        ConvertOptions o = quiet();
        o.compression = c;
        convertFile(d / "in.vdb", d / "mid.nvdb", o);
        convertFile(d / "mid.nvdb", d / "out.vdb", o);
        auto back = readGrid(d / "out.vdb");
        ASSERT_TRUE(back);
        EXPECT_EQ(back->activeVoxelCount(), g->activeVoxelCount()) << c;
        auto b = back->getConstAccessor();
        for (auto it = g->cbeginValueOn(); it; ++it)
            if (it.isVoxelValue()) {
                EXPECT_EQ(b.getValue(it.getCoord()), *it) << c;
            }
        EXPECT_EQ(b.getValue({70, 70, 70}), 0.75f) << c;  // inside the tile
        EXPECT_NEAR(back->voxelSize()[0], 0.3, 1e-12);
    }
}

TEST(Convert, CubeMeshBecomesALevelSetAndAFog)
{
    TempDir d;
    {
        std::ofstream obj(d / "cube.obj");
        obj << "v 0 0 0\nv 2 0 0\nv 2 2 0\nv 0 2 0\nv 0 0 2\nv 2 0 2\nv 2 2 2\nv 0 2 2\n"
               "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n";
    }
    ConvertOptions o = quiet();
    o.input.voxelSize = 0.1;
    convertFile(d / "cube.obj", d / "ls.vdb", o);
    auto ls = readGrid(d / "ls.vdb");
    ASSERT_TRUE(ls);
    EXPECT_EQ(ls->getGridClass(), openvdb::GRID_LEVEL_SET);
    // Along x through the cube's middle, the distance changes sign within half a voxel of the faces.
    auto acc = ls->getConstAccessor();
    std::vector<double> crossings;
    for (int i = -4; i < 25; ++i) {
        double a = acc.getValue({i, 10, 10}), b = acc.getValue({i + 1, 10, 10});
        if ((a < 0) != (b < 0)) crossings.push_back(0.1 * (i + a / (a - b)));
    }
    ASSERT_EQ(crossings.size(), 2u);
    EXPECT_NEAR(crossings[0], 0.0, 0.05);
    EXPECT_NEAR(crossings[1], 2.0, 0.05);
    o.input.fog = true;
    convertFile(d / "cube.obj", d / "fog.vdb", o);
    auto fog = readGrid(d / "fog.vdb");
    EXPECT_EQ(fog->getConstAccessor().getValue({10, 10, 10}), 1.0f);
    EXPECT_EQ(fog->getConstAccessor().getValue({30, 10, 10}), 0.0f);
}

TEST(Convert, OperationsApplyInOrder)
{
    TempDir d;
    std::vector<float> data = patternData();
    nifti_1_header h = niftiHeader(DT_FLOAT32, 32);
    writeNifti(d / "a.nii", h, data.data(), data.size() * 4);
    ConvertOptions o = quiet();
    // Threshold at 200 keeps k >= 2 (values 201..); the window maps 200..500 to 0..1.
    o.ops.push_back({ConvertOp::Kind::Threshold, {200}});
    o.ops.push_back({ConvertOp::Kind::Window, {200, 500}});
    convertFile(d / "a.nii", d / "a.vdb", o);
    auto g = readGrid(d / "a.vdb");
    EXPECT_EQ(g->activeVoxelCount(), openvdb::Index64(NX * NY * 3));
    EXPECT_FLOAT_EQ(g->getConstAccessor().getValue({1, 2, 3}), (pattern(1, 2, 3) - 200.f) / 300.f);
    // The other order: the window first makes every value <= 1, so the threshold removes everything.
    std::swap(o.ops[0], o.ops[1]);
    convertFile(d / "a.nii", d / "b.vdb", o);
    EXPECT_EQ(readGrid(d / "b.vdb")->activeVoxelCount(), 0u);
}

TEST(Convert, Nifti2SformInDouble)
{
    TempDir d;
    nifti_2_header h;
    std::memset(&h, 0, sizeof h);
    h.sizeof_hdr = 540;
    std::memcpy(h.magic, "n+2\0\r\n\032\n", 8);  // the NIfTI-2 signature
    h.datatype = DT_FLOAT32;
    h.bitpix = 32;
    h.dim[0] = 3;
    h.dim[1] = NX;
    h.dim[2] = NY;
    h.dim[3] = NZ;
    for (int k = 4; k < 8; ++k) h.dim[k] = 1;
    h.pixdim[0] = 1;
    h.pixdim[1] = h.pixdim[2] = h.pixdim[3] = 1;
    h.vox_offset = 544;
    h.sform_code = 2;
    // Doubles: a placement no float could hold (a 1e-7 offset 1e6 away).
    double rows[3][4] = {{0.3, 0.1, 0, 1e6 + 1e-7}, {0, 0.4, 0.05, -2.5}, {0.02, 0, 0.9, 7.25}};
    std::memcpy(h.srow_x, rows[0], sizeof rows[0]);
    std::memcpy(h.srow_y, rows[1], sizeof rows[1]);
    std::memcpy(h.srow_z, rows[2], sizeof rows[2]);
    std::vector<float> data = patternData();
    writeNifti(d / "a.nii", h, data.data(), data.size() * 4);
    convertFile(d / "a.nii", d / "a.vdb", quiet());
    glm::dmat4 m(1.0);
    for (int r = 0; r < 3; ++r)
        for (int col = 0; col < 4; ++col) m[col][r] = rows[r][col];
    expectPlaced(d / "a.vdb", m);
}

TEST(Convert, CubeAsStlOffAndBinaryPly)
{
    TempDir d;
    const float v[8][3] = {{0, 0, 0}, {2, 0, 0}, {2, 2, 0}, {0, 2, 0}, {0, 0, 2}, {2, 0, 2}, {2, 2, 2}, {0, 2, 2}};
    const int t[12][3] = {{0, 3, 2}, {0, 2, 1}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
                          {1, 2, 6}, {1, 6, 5}, {2, 3, 7}, {2, 7, 6}, {3, 0, 4}, {3, 4, 7}};
    {
        std::ofstream stl(d / "cube.stl");
        stl << "solid cube\n";
        for (auto& f : t) {
            stl << " facet normal 0 0 0\n  outer loop\n";
            for (int k = 0; k < 3; ++k) stl << "   vertex " << v[f[k]][0] << " " << v[f[k]][1] << " " << v[f[k]][2] << "\n";
            stl << "  endloop\n endfacet\n";
        }
        stl << "endsolid cube\n";
        std::ofstream off(d / "cube.off");
        off << "OFF\n8 12 0\n";
        for (auto& p : v) off << p[0] << " " << p[1] << " " << p[2] << "\n";
        for (auto& f : t) off << "3 " << f[0] << " " << f[1] << " " << f[2] << "\n";
        std::ofstream ply(d / "cube.ply", std::ios::binary);
        ply << "ply\nformat binary_little_endian 1.0\nelement vertex 8\nproperty float x\nproperty float y\nproperty float z\n"
               "element face 12\nproperty list uchar int vertex_indices\nend_header\n";
        ply.write(reinterpret_cast<const char*>(v), sizeof v);
        for (auto& f : t) {
            unsigned char n = 3;
            ply.write(reinterpret_cast<const char*>(&n), 1);
            ply.write(reinterpret_cast<const char*>(f), 12);
        }
    }
    for (const char* name : {"cube.stl", "cube.off", "cube.ply"}) {
        ConvertOptions o = quiet();
        o.input.voxelSize = 0.1;
        o.input.fog = true;
        ConvertReport r = convertFile(d / name, d / "fog.vdb", o);
        EXPECT_EQ(r.triangles, 12u) << name;
        EXPECT_TRUE(r.notes.empty()) << name << ": " << (r.notes.empty() ? "" : r.notes[0]);  // closed: no warning
        auto fog = readGrid(d / "fog.vdb");
        auto acc = fog->getConstAccessor();
        EXPECT_EQ(acc.getValue({10, 10, 10}), 1.0f) << name;
        EXPECT_EQ(acc.getValue({10, 10, 25}), 0.0f) << name;
        EXPECT_EQ(fog->evalActiveVoxelBoundingBox(), openvdb::CoordBBox({0, 0, 0}, {20, 20, 20})) << name;
    }
}

TEST(Convert, ClipResamplePruneHalfAndName)
{
    TempDir d;
    openvdb::initialize();
    auto g = openvdb::FloatGrid::create(0.f);
    g->setTransform(openvdb::math::Transform::createLinearTransform(0.5));
    g->tree().fill(openvdb::CoordBBox({0, 0, 0}, {31, 31, 31}), 2.0f, true);
    g->tree().voxelizeActiveTiles();  // leaves, so that --prune has something to collapse
    g->setName("density");
    openvdb::io::File f(d / "in.vdb");
    f.write({g});
    f.close();
    // Clip to the world box x in [0, 5]: voxel centres 0 .. 10 (x = 0.5 i).
    ConvertOptions o = quiet();
    ConvertOp clip{ConvertOp::Kind::Clip, {0, -100, -100, 5, 100, 100}};
    o.ops = {clip};
    convertFile(d / "in.vdb", d / "clip.vdb", o);
    auto c = readGrid(d / "clip.vdb");
    EXPECT_EQ(c->evalActiveVoxelBoundingBox(), openvdb::CoordBBox({0, 0, 0}, {10, 31, 31}));
    // Resample to voxel 1: the constant stays 2 inside, the grid keeps its world extent.
    o.ops = {{ConvertOp::Kind::Resample, {1.0}}};
    convertFile(d / "in.vdb", d / "res.vdb", o);
    auto r = readGrid(d / "res.vdb");
    EXPECT_DOUBLE_EQ(r->voxelSize()[0], 1.0);
    EXPECT_FLOAT_EQ(r->getConstAccessor().getValue({8, 8, 8}), 2.0f);
    openvdb::CoordBBox rb = r->evalActiveVoxelBoundingBox();
    EXPECT_NEAR(rb.max().x(), 15.5, 1.0);  // world 15.5 = the last voxel centre, within a voxel
    // Prune: 64 constant leaves become tiles.
    o.ops = {{ConvertOp::Kind::Prune, {}}};
    ConvertReport pr = convertFile(d / "in.vdb", d / "prune.vdb", o);
    EXPECT_EQ(g->tree().leafCount(), 64u);
    EXPECT_EQ(pr.leaves, 0u);
    EXPECT_EQ(pr.activeVoxels, 32u * 32u * 32u);
    // --half and --name: 16-bit storage (2.0 is exact in half), the grid's new name.
    o.ops.clear();
    o.half = true;
    o.name = "smoke";
    o.compression = "zip";
    convertFile(d / "in.vdb", d / "half.vdb", o);
    openvdb::io::File h(d / "half.vdb");
    h.open();
    EXPECT_TRUE(h.hasGrid("smoke"));
    auto hg = openvdb::gridPtrCast<openvdb::FloatGrid>(h.readGrid("smoke"));
    h.close();
    EXPECT_TRUE(hg->saveFloatAsHalf());
    EXPECT_EQ(hg->getConstAccessor().getValue({3, 4, 5}), 2.0f);
}

TEST(Convert, MrcNonOrthogonalCell)
{
    TempDir d;
    std::vector<float> data = patternData();
    const int n[3] = {NX, NY, NZ}, zero[3] = {0, 0, 0}, xyz[3] = {1, 2, 3};
    // A hexagonal cell: gamma 120 degrees puts b in the xy plane at 120 degrees from a.
    const float cell[6] = {2.4f, 3.0f, 5.5f, 90, 90, 120}, origin[3] = {1, 2, 3};
    auto h = mrcHeader(2, n, zero, xyz, cell, origin);
    h.insert(h.end(), reinterpret_cast<unsigned char*>(data.data()), reinterpret_cast<unsigned char*>(data.data() + data.size()));
    writeBytes(d / "hex.mrc", h.data(), h.size());
    convertFile(d / "hex.mrc", d / "hex.vdb", quiet());
    const double c120 = std::cos(120.0 * M_PI / 180.0), s120 = std::sin(120.0 * M_PI / 180.0);
    glm::dmat4 m(1.0);
    m[0] = glm::dvec4(double(2.4f) / NX, 0, 0, 0);
    m[1] = glm::dvec4(double(3.0f) / NY * c120, double(3.0f) / NY * s120, 0, 0);
    m[2] = glm::dvec4(0, 0, double(5.5f) / NZ, 0);
    m[3] = glm::dvec4(1, 2, 3, 1);
    expectPlaced(d / "hex.vdb", m);
}

TEST(Convert, OpenMeshIsWarnedAbout)
{
    TempDir d;
    {  // the cube without its top face: four open edges
        std::ofstream obj(d / "open.obj");
        obj << "v 0 0 0\nv 2 0 0\nv 2 2 0\nv 0 2 0\nv 0 0 2\nv 2 0 2\nv 2 2 2\nv 0 2 2\n"
               "f 1 4 3 2\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n";
    }
    ConvertOptions o = quiet();
    o.input.voxelSize = 0.1;
    ConvertReport r = convertFile(d / "open.obj", d / "open.vdb", o);
    ASSERT_EQ(r.notes.size(), 1u);
    EXPECT_NE(r.notes[0].find("open or non-manifold (4 edges"), std::string::npos) << r.notes[0];
    EXPECT_NE(r.notes[0].find("generalized winding number"), std::string::npos) << r.notes[0];
    // Written, as documented: an open mesh has no volume to check its conversion against.
    EXPECT_EQ(r.volumeBound, 0.0);
    EXPECT_EQ(access((d / "open.vdb").c_str(), F_OK), 0);
    // Its inside: w is 5/6 at the centre (the missing face subtends a sixth of the sphere of directions),
    // so the centre is inside, deep enough to be the level set's inside value; beside and below the cube
    // is outside.
    auto ls = readGrid(d / "open.vdb");
    EXPECT_EQ(ls->getGridClass(), openvdb::GRID_LEVEL_SET);
    auto acc = ls->getConstAccessor();
    EXPECT_EQ(acc.getValue({10, 10, 10}), -ls->background());
    EXPECT_GT(acc.getValue({30, 10, 10}), 0.f);
    EXPECT_GT(acc.getValue({10, 10, -5}), 0.f);
}

// The volume a closed mesh encloses, by signed tetrahedra (double).
double meshVolume(const Mesh& m)
{
    double v = 0;
    for (const auto& f : m.t) {
        const auto &a = m.v[size_t(f[0])], &b = m.v[size_t(f[1])], &c = m.v[size_t(f[2])];
        v += (double(a[0]) * (double(b[1]) * c[2] - double(b[2]) * c[1]) - double(a[1]) * (double(b[0]) * c[2] - double(b[2]) * c[0]) +
              double(a[2]) * (double(b[0]) * c[1] - double(b[1]) * c[0])) / 6.0;
    }
    return v;
}

// Inside volumes of fogs: voxels with density > 0 (centres where the level set is negative), world units.
double fogInside(const std::string& vdb, double vs, openvdb::BBoxd* box = nullptr)
{
    auto fog = readGrid(vdb);
    double n = 0;
    for (auto it = fog->cbeginValueOn(); it; ++it)
        if (*it > 0.f) n += double(it.getVoxelCount());
    if (box) {
        const openvdb::CoordBBox b = fog->evalActiveVoxelBoundingBox();
        *box = b.empty() ? openvdb::BBoxd() : openvdb::BBoxd(b.min().asVec3d() * vs, b.max().asVec3d() * vs);
    }
    return n * vs * vs * vs;
}

double meshArea(const Mesh& m)
{
    double a = 0;
    for (const auto& f : m.t) {
        const glm::dvec3 p(m.v[size_t(f[0])][0], m.v[size_t(f[0])][1], m.v[size_t(f[0])][2]);
        const glm::dvec3 q(m.v[size_t(f[1])][0], m.v[size_t(f[1])][1], m.v[size_t(f[1])][2]);
        const glm::dvec3 r(m.v[size_t(f[2])][0], m.v[size_t(f[2])][1], m.v[size_t(f[2])][2]);
        a += 0.5 * glm::length(glm::cross(q - p, r - p));
    }
    return a;
}

// STL stores every triangle's corners anew with the face normal: welded by position, closed meshes are
// closed (no open-mesh warning), and every conversion encloses the mesh's volume within the bound the
// converter states, a fraction of h A (checked by the converter itself and again here), for a cube whose
// faces lie on voxel centres at 0.1, the same cube rotated, a sphere, and an octahedron with its corners on
// voxel centres. The fog written holds the same inside, counted by voxel
// centres: those differ from the volume only for voxels whose cube the surface crosses, within
// sqrt(3) h / 2 of it, so by 2 h A at most.
TEST(Convert, StlMeshesAreWeldedAndTheirConversionsEncloseTheirVolume)
{
    TempDir d;
    struct Case { std::string name; Mesh mesh; };
    Mesh rotated = cubeMesh(-0.7f, 1.9f), octahedron;
    const glm::dmat4 turn = glm::rotate(glm::rotate(glm::dmat4(1.0), 0.7, glm::dvec3(0, 1, 0)), 0.3, glm::dvec3(1, 0, 0));
    for (auto& p : rotated.v) {
        const glm::dvec4 q = turn * glm::dvec4(p[0], p[1], p[2], 1.0);
        p = {float(q.x), float(q.y), float(q.z)};
    }
    octahedron.v = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    octahedron.t = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
    std::vector<Case> cases = {{"cube", cubeMesh(-0.7f, 1.9f)}, {"rotated", rotated}, {"sphere", icosphere(3, 1.1f, {0.3f, -0.2f, 0.1f})},
                               {"octahedron", octahedron}};
    for (const Case& c : cases)
        for (bool binary : {false, true}) {
            const std::string stl = d / (c.name + (binary ? "-bin.stl" : "-ascii.stl"));
            writeStl(stl, c.mesh, binary);
            for (double vs : {0.2, 0.1, 0.07, 0.03}) {
                ConvertOptions o = quiet();
                o.input.voxelSize = vs;
                o.input.fog = true;
                ConvertReport r = convertFile(stl, d / "fog.vdb", o);
                const double A = meshArea(c.mesh);
                const std::string what = stl + " at " + std::to_string(vs);
                EXPECT_EQ(r.triangles, c.mesh.t.size()) << what;
                EXPECT_TRUE(r.notes.empty()) << what << ": " << (r.notes.empty() ? "" : r.notes[0]);
                // The mesh's volume in float vertices, to float rounding of its coordinates (1e-6 relative).
                EXPECT_NEAR(r.meshVolume, meshVolume(c.mesh), 1e-6 * meshVolume(c.mesh)) << what;
                ASSERT_GT(r.volumeBound, 0.0) << what;
                EXPECT_LE(std::abs(r.gridVolume - r.meshVolume), r.volumeBound) << what;
                EXPECT_LT(r.volumeBound, 0.25 * vs * A) << what;
                // Voxels with density > 0 are those with a negative distance.
                const double inside = fogInside(d / "fog.vdb", vs);
                EXPECT_LE(std::abs(inside - r.meshVolume), 2.0 * vs * A) << what;
                EXPECT_GT(inside, 0.5 * r.meshVolume) << what;  // not nearly empty
            }
        }
}

// A closed mesh whose pieces face opposite ways encloses, by its own orientation, nothing (the second
// cube cancels the first); its level set encloses both cubes. The check refuses it and writes nothing;
// --no-volume-check writes it. Two cubes that overlap (a closed mesh that intersects itself) enclose, by
// their signed tetrahedra, the overlap twice; the level set encloses it once: refused too.
TEST(Convert, MeshConversionThatMissesTheMeshVolumeFails)
{
    TempDir d;
    Mesh m = cubeMesh(0.f, 1.f), other = cubeMesh(2.f, 1.f);
    for (auto& f : other.t) {
        std::swap(f[1], f[2]);  // inside out
        for (int& i : f) i += int(m.v.size());
    }
    m.v.insert(m.v.end(), other.v.begin(), other.v.end());
    m.t.insert(m.t.end(), other.t.begin(), other.t.end());
    writeStl(d / "two.stl", m, true);
    ConvertOptions o = quiet();
    // The bound: h A / 16 = 0.075 plus h^2 / 8 x 24 edges x (pi / 2 + 2) = 0.11, well below the 2 by which
    // the volumes differ (the old bound, 4 h A = 4.8, let it through).
    o.input.voxelSize = 0.1;
    try {
        convertFile(d / "two.stl", d / "two.vdb", o);
        FAIL() << "a conversion that does not enclose the mesh's volume was written";
    } catch (const IoError& e) {
        EXPECT_NE(std::string(e.what()).find("nothing was written"), std::string::npos) << e.what();
    }
    EXPECT_NE(access((d / "two.vdb").c_str(), F_OK), 0);
    o.input.checkVolume = false;
    ConvertReport r = convertFile(d / "two.stl", d / "two.vdb", o);
    EXPECT_NEAR(r.gridVolume, 2.0, r.volumeBound);
    EXPECT_EQ(access((d / "two.vdb").c_str(), F_OK), 0);

    // Overlapping by a quarter: the mesh 2, the level set 1.75; the bound at 0.05 is 0.064 (it was 2.4).
    Mesh both = cubeMesh(0.f, 1.f), shifted = cubeMesh(0.f, 1.f);
    for (auto& p : shifted.v) p[0] += 0.5f, p[1] += 0.5f;
    for (auto& f : shifted.t)
        for (int& i : f) i += int(both.v.size());
    both.v.insert(both.v.end(), shifted.v.begin(), shifted.v.end());
    both.t.insert(both.t.end(), shifted.t.begin(), shifted.t.end());
    writeStl(d / "overlap.stl", both, true);
    o.input.checkVolume = true;
    o.input.voxelSize = 0.05;
    EXPECT_THROW(convertFile(d / "overlap.stl", d / "overlap.vdb", o), IoError);
    EXPECT_NE(access((d / "overlap.vdb").c_str(), F_OK), 0);
}

// ------------------------------------------------------------------------------------------------------
// Open meshes: the generalized winding number (src/convert/winding.h) decides their inside.

namespace {

// The mesh less the triangles whose centroids lie within `radius` of p: a hole there.
Mesh withHole(const Mesh& m, const glm::dvec3& p, double radius)
{
    Mesh out;
    out.v = m.v;
    for (const auto& f : m.t) {
        glm::dvec3 c(0.0);
        for (int k = 0; k < 3; ++k) c += glm::dvec3(m.v[size_t(f[k])][0], m.v[size_t(f[k])][1], m.v[size_t(f[k])][2]) / 3.0;
        if (glm::length(c - p) >= radius) out.t.push_back(f);
    }
    return out;
}

WindingNumber windingOf(const Mesh& m)
{
    std::vector<glm::vec3> points;
    for (const auto& p : m.v) points.emplace_back(p[0], p[1], p[2]);
    std::vector<glm::uvec3> tris;
    for (const auto& f : m.t) tris.emplace_back(f[0], f[1], f[2]);
    return WindingNumber(points, tris);
}

// What at() is held to at beta 2, against exact(): its second-order expansion measured at most 0.007 over
// random points in and near the Stanford bunny and the decimated Stanford dragons; the converter trusts it
// to 0.05 (kTrust in winding.cpp).
constexpr double kFastWinding = 0.02;

} // namespace

// A closed outward-facing sphere: w is exactly 1 inside, 0 outside (the solid angles sum to 4 pi or 0, to
// rounding: 1e-9), -1 inside when turned inside out; the fast sum agrees to kFastWinding.
TEST(Winding, OneInsideZeroOutsideAClosedSphere)
{
    Mesh m = icosphere(3, 1.f, {0.2f, -0.1f, 0.05f}), flipped = m;
    for (auto& f : flipped.t) std::swap(f[1], f[2]);
    const WindingNumber wn = windingOf(m), wf = windingOf(flipped);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const glm::dvec3 c(0.2, -0.1, 0.05);
    int inside = 0, outside = 0;
    while (inside < 200 || outside < 200) {
        const glm::dvec3 p = c + 2.0 * glm::dvec3(u(rng), u(rng), u(rng));
        const double r = glm::length(p - c);
        // The icosphere lies between its faces (at least 0.98 from the centre at 3 levels) and the sphere.
        if (r > 0.97 && r < 1.03) continue;
        const double want = r < 1.0 ? 1.0 : 0.0;
        (r < 1.0 ? inside : outside)++;
        EXPECT_NEAR(wn.exact(p), want, 1e-9) << p.x << " " << p.y << " " << p.z;
        EXPECT_NEAR(wn.at(p), want, kFastWinding) << p.x << " " << p.y << " " << p.z;
        EXPECT_NEAR(wf.at(p), -want, kFastWinding) << p.x << " " << p.y << " " << p.z;
    }
    EXPECT_EQ(wn.boundaryLength(), 0.0);  // closed: every edge cancels
}

// An open mesh (a sphere with a hole, and an open wavy sheet beside it): the hierarchical sum is the brute
// force sum of exact solid angles to kFastWinding at random points in its box and near its surface. Off the
// surface the gradient of w is within gradientBound() (central differences, 1e-5 steps), and along a short
// segment w changes by jump()'s crossings plus at most the segment's length times the bound.
TEST(Winding, FastSumMatchesExactSolidAnglesOnAnOpenMesh)
{
    Mesh m = withHole(icosphere(4, 1.f), glm::dvec3(0.6, 0.0, 0.8), 0.5);
    const int n = 24, base = int(m.v.size());
    for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i) {
            const float x = 1.3f + 1.5f * float(i) / n, y = -0.75f + 1.5f * float(j) / n;
            m.v.push_back({x, y, 0.2f * std::sin(4.f * x) * std::cos(3.f * y)});
        }
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            const int a = base + j * (n + 1) + i;
            m.t.push_back({a, a + 1, a + n + 2});
            m.t.push_back({a, a + n + 2, a + n + 1});
        }
    const WindingNumber wn = windingOf(m);
    EXPECT_GT(wn.boundaryLength(), 0.0);
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    double worst = 0.0;
    for (int k = 0; k < 600; ++k) {
        glm::dvec3 p;
        if (k % 2) {
            p = glm::dvec3(-1.2 + 4.2 * u(rng), -1.2 + 2.4 * u(rng), -1.2 + 2.4 * u(rng));
        } else {  // within 0.05 of a random triangle's random point
            const auto& f = m.t[rng() % m.t.size()];
            double a = u(rng), b = u(rng);
            if (a + b > 1.0) a = 1.0 - a, b = 1.0 - b;
            for (int c = 0; c < 3; ++c)
                p[c] = m.v[size_t(f[0])][c] * (1 - a - b) + m.v[size_t(f[1])][c] * a + m.v[size_t(f[2])][c] * b + 0.1 * (u(rng) - 0.5);
        }
        const double exact = wn.exact(p), fast = wn.at(p);
        worst = std::max(worst, std::abs(fast - exact));
        EXPECT_NEAR(fast, exact, kFastWinding) << p.x << " " << p.y << " " << p.z;

        // The gradient bound, on a box around p that no triangle meets.
        const double eps = 1e-5, r = 0.01;
        if (!wn.meets(p - r, p + r)) {
            glm::dvec3 g;
            for (int c = 0; c < 3; ++c) {
                glm::dvec3 e(0.0);
                e[c] = eps;
                g[c] = (wn.exact(p + e) - wn.exact(p - e)) / (2 * eps);
            }
            const double bound = wn.gradientBound(p - r, p + r, wn.gap(p - r, p + r));
            EXPECT_LE(glm::length(g), bound * (1 + 1e-6) + 1e-6) << p.x << " " << p.y << " " << p.z;
        }
        // A segment of length 0.05: the jumps account for w's change but for the smooth part.
        const glm::dvec3 q = p + 0.05 * glm::normalize(glm::dvec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5));
        std::vector<uint32_t> near;
        const glm::dvec3 lo = glm::min(p, q), hi = glm::max(p, q);
        wn.trianglesIn(lo, hi, near);
        int count = 0;
        if (wn.jump(near, p, q, count)) {
            const double smooth = wn.exact(q) - wn.exact(p) - count;
            EXPECT_LE(std::abs(smooth), 0.05 * wn.gradientBound(lo, hi, 0.0) + 1e-9) << p.x << " " << p.y << " " << p.z << " jumps " << count;
        }
    }
    std::printf("largest |fast - exact| over 600 points: %.3g\n", worst);
}

namespace {

// A sphere with a hole converted with --fog at three voxel sizes, against the closed sphere converted by
// OpenVDB's path at the same sizes. The inside is |w| >= 1/2: the sphere less a lens between the hole's
// cap (where w crosses 1/2) and the removed patch, which lies in the spherical segment cut off at the hole
// (volume `segment`). Voxel centres elsewhere are counted alike, so besides the lens the counts can differ
// only for voxels within a voxel of the rim (length `rim`: (2h)^2 per unit length) or within half a voxel
// of the cap (area at most `cap`: cap x h), whose lattice counts need not match the volumes. So, at each h:
// closed - segment - slack <= open <= closed + slack; across sizes the open volumes differ by at most the
// closed ones' difference plus both slacks (the cap does not move with h); and every inside voxel lies in
// the mesh's box (no leak, and nothing outside it).
void expectHoleKeepsTheInside(const Mesh& closed, const Mesh& open, double segment, double rim, double cap, const std::vector<double>& sizes)
{
    TempDir d;
    writeStl(d / "closed.stl", closed, true);
    writeStl(d / "open.stl", open, true);
    std::vector<double> vc, vo;
    for (double vs : sizes) {
        ConvertOptions o = quiet();
        o.input.voxelSize = vs;
        o.input.fog = true;
        convertFile(d / "closed.stl", d / "closed.vdb", o);
        ConvertReport r = convertFile(d / "open.stl", d / "open.vdb", o);
        ASSERT_EQ(r.notes.size(), 1u);
        EXPECT_NE(r.notes[0].find("generalized winding number"), std::string::npos) << r.notes[0];
        // Without --fog: a valid narrow-band level set by OpenVDB's checks (class, uniform scale, no active
        // tiles, finite values, active ones within +-background, inactive ones at exactly +-background),
        // its background 3 voxels (checkBackground itself fails closed meshes too: 3 x 0.08f < 3 x 0.08).
        o.input.fog = false;
        convertFile(d / "open.stl", d / "ls.vdb", o);
        auto ls = readGrid(d / "ls.vdb");
        openvdb::tools::CheckLevelSet<openvdb::FloatGrid> check(*ls);
        EXPECT_EQ(check.checkClassType() + check.checkTransform() + check.checkTiles() + check.checkFinite() + check.checkRange() +
                      check.checkInactiveValues(),
                  "")
            << "voxel size " << vs;
        EXPECT_NEAR(ls->background(), 3.0 * vs, 1e-6 * vs) << "voxel size " << vs;
        // A distance changes by at most h between face neighbours, so where the sign changes between two
        // (across the surface, or across the hole's cap where w crosses 1/2 and no triangle lies between)
        // |a| + |b| <= h: the zero crossing lies between them, inside the band. 1.01 h: float distances.
        {
            openvdb::FloatGrid::ConstAccessor acc = ls->getConstAccessor();
            size_t pairs = 0, wide = 0;
            for (auto leaf = ls->tree().cbeginLeaf(); leaf; ++leaf)
                for (openvdb::Index i = 0; i < openvdb::FloatTree::LeafNodeType::SIZE; ++i) {
                    const openvdb::Coord c = leaf->offsetToGlobalCoord(i);
                    const float a = leaf->getValue(i);
                    for (int k = 0; k < 6; ++k) {
                        openvdb::Coord n = c;
                        n[k / 2] += k % 2 ? 1 : -1;
                        const float b = acc.getValue(n);
                        if ((a < 0.f) == (b < 0.f)) continue;
                        ++pairs;
                        if (std::abs(a) + std::abs(b) > 1.01 * vs) ++wide;
                    }
                }
            EXPECT_GT(pairs, 0u) << "voxel size " << vs;
            EXPECT_EQ(wide, 0u) << "voxel size " << vs << ": of " << pairs << " sign changes between neighbours";
        }
        openvdb::BBoxd box;
        vc.push_back(fogInside(d / "closed.vdb", vs));
        vo.push_back(fogInside(d / "open.vdb", vs, &box));
        const double slack = 4.0 * rim * vs * vs + cap * vs;
        std::printf("voxel %g: closed %.5f, open %.5f (segment %.4f, slack %.4f)\n", vs, vc.back(), vo.back(), segment, slack);
        EXPECT_GE(vo.back(), vc.back() - segment - slack) << "voxel size " << vs << ": the inside leaked";
        EXPECT_LE(vo.back(), vc.back() + slack) << "voxel size " << vs;
        for (int c = 0; c < 3; ++c) {
            double lo = 1e30, hi = -1e30;
            for (const auto& p : open.v) lo = std::min(lo, double(p[c])), hi = std::max(hi, double(p[c]));
            EXPECT_GE(box.min()[c], lo - vs) << "voxel size " << vs << ": inside voxels outside the mesh's box";
            EXPECT_LE(box.max()[c], hi + vs) << "voxel size " << vs << ": inside voxels outside the mesh's box";
        }
    }
    for (size_t i = 0; i < sizes.size(); ++i)
        for (size_t j = i + 1; j < sizes.size(); ++j)
            EXPECT_LE(std::abs(vo[i] - vo[j]), std::abs(vc[i] - vc[j]) + 4.0 * rim * (sizes[i] * sizes[i] + sizes[j] * sizes[j]) +
                                                   cap * (sizes[i] + sizes[j]))
                << "voxel sizes " << sizes[i] << " and " << sizes[j] << ": " << vo[i] << " and " << vo[j];
}

// The spherical segment of a sphere (radius R) within distance rho of a point on it: its height is
// rho^2 / (2 R), its volume pi t^2 (3 R - t) / 3.
double segmentVolume(double R, double rho)
{
    const double t = rho * rho / (2.0 * R);
    return M_PI * t * t * (3.0 * R - t) / 3.0;
}

} // namespace

// One triangle (edges about 0.13) missing from a sphere: smaller than the voxel at 0.25, about four voxels
// at 0.03, where OpenVDB's sign flood fill runs in through it and empties the inside.
TEST(Convert, OpenMeshWithAHoleSmallerThanTheVoxelKeepsItsInside)
{
    const glm::dvec3 c(0.031, -0.017, 0.012), dir = glm::normalize(glm::dvec3(0.3, 0.5, 0.8));
    const Mesh closed = icosphere(3, 1.f, {float(c.x), float(c.y), float(c.z)});
    const Mesh open = withHole(closed, c + dir, 0.06);
    ASSERT_EQ(open.t.size() + 1, closed.t.size());  // one triangle gone
    // Its corners lie within 0.13 of the point; its rim is its three edges, its cap within a disk of 0.13.
    expectHoleKeepsTheInside(closed, open, segmentVolume(1.0, 0.13), 3 * 0.14, M_PI * 0.13 * 0.13, {0.25, 0.08, 0.03});
}

// A hole of diameter about 0.9 (44 open edges) in a unit sphere, larger than the voxel at every size: the
// cap where w crosses 1/2 spans it; OpenVDB's flood fill empties the inside at all three sizes.
TEST(Convert, OpenMeshWithAHoleLargerThanTheVoxelIsCappedAtEveryVoxelSize)
{
    const glm::dvec3 c(0.031, -0.017, 0.012), dir = glm::normalize(glm::dvec3(0.3, 0.5, 0.8));
    const Mesh closed = icosphere(3, 1.f, {float(c.x), float(c.y), float(c.z)});
    const Mesh open = withHole(closed, c + dir, 0.45);
    // Removed centroids lie within 0.45 of the point, their corners within 0.45 + 0.1: the rim is a loop of
    // radius at most 0.55, the cap no larger than that disk (it is about flat).
    expectHoleKeepsTheInside(closed, open, segmentVolume(1.0, 0.55), 2 * M_PI * 0.55, M_PI * 0.55 * 0.55, {0.2, 0.07, 0.03});
}

// The same hole facing +x: the cap's sign changes then lie between x neighbours, many of them across the
// faces of leaves (whose neighbours are read from the next leaf).
TEST(Convert, OpenMeshWithAHoleFacingXIsCappedAcrossLeafFaces)
{
    const glm::dvec3 c(0.031, -0.017, 0.012), dir = glm::normalize(glm::dvec3(1.0, 0.05, 0.02));
    const Mesh closed = icosphere(3, 1.f, {float(c.x), float(c.y), float(c.z)});
    const Mesh open = withHole(closed, c + dir, 0.45);
    expectHoleKeepsTheInside(closed, open, segmentVolume(1.0, 0.55), 2 * M_PI * 0.55, M_PI * 0.55 * 0.55, {0.07, 0.03});
}

// The same open sphere inside out (every triangle's corners reversed, as some exporters write): w is -1
// inside, and |w| >= 1/2 keeps the inside (a rule on w alone would find none).
TEST(Convert, InsideOutOpenMeshKeepsItsInside)
{
    const glm::dvec3 c(0.031, -0.017, 0.012), dir = glm::normalize(glm::dvec3(0.3, 0.5, 0.8));
    Mesh closed = icosphere(3, 1.f, {float(c.x), float(c.y), float(c.z)});
    for (auto& t : closed.t) std::swap(t[1], t[2]);
    const Mesh open = withHole(closed, c + dir, 0.45);
    expectHoleKeepsTheInside(closed, open, segmentVolume(1.0, 0.55), 2 * M_PI * 0.55, M_PI * 0.55 * 0.55, {0.07});
}

// A voxel size whose narrow band cannot fit in memory is refused before anything is allocated, naming the
// voxel count and a voxel size that fits (which is itself accepted by the same estimate).
TEST(Convert, MeshTooFineForMemoryIsRefusedBeforeAllocating)
{
    TempDir d;
    writeStl(d / "s.stl", icosphere(2, 1.f), true);
    ConvertOptions o = quiet();
    o.input.voxelSize = 1e-4;  // about 7.5e9 band voxels, 360 GB
    try {
        convertFile(d / "s.stl", d / "s.vdb", o);
        FAIL() << "accepted";
    } catch (const UsageError& e) {
        std::string msg = e.what();
        EXPECT_NE(msg.find("voxels ("), std::string::npos) << msg;
        size_t at = msg.find("voxel size ", msg.find("available"));
        ASSERT_NE(at, std::string::npos) << msg;
        double fits = std::stod(msg.substr(at + 11));
        EXPECT_GT(fits, o.input.voxelSize) << msg;
    }
    EXPECT_NE(access((d / "s.vdb").c_str(), F_OK), 0);
}

// ------------------------------------------------------------------------------------------------------
// The scientific formats: files written by VTK and pydicom (fixtures: tests/convert/vtk_files.py and
// dicom_files.py), and by the tests themselves from the formats' specifications.

namespace {

// A fixture folder written by a Python script; without it (the package missing) the test is skipped with
// the reason, except under CI=true, where it fails.
bool fixture(const char* dir, const char* what)
{
    if (access((std::string(dir) + "/expect.txt").c_str(), F_OK) == 0) return true;
    const char* ci = std::getenv("CI");
    if (ci && std::string(ci) == "true") ADD_FAILURE() << dir << " was not made (" << what << " missing?) and CI=true";
    return false;
}

// Lines "NAME c0x c0y c0z c1x c1y c1z c2x c2y c2z ox oy oz [scale offset]" of expect.txt (or another list).
std::vector<std::pair<std::string, glm::dmat4>> expected(const std::string& dir, const std::string& list = "expect.txt")
{
    std::ifstream in(dir + "/" + list);
    std::vector<std::pair<std::string, glm::dmat4>> out;
    std::string name;
    while (in >> name) {
        glm::dmat4 m(1.0);
        for (int col = 0; col < 4; ++col)
            for (int r = 0; r < 3; ++r) in >> m[col][r];
        std::string rest;
        std::getline(in, rest);
        out.push_back({name, m});
    }
    return out;
}

} // namespace

// Every layout VTK writes: placed as VTK places them (origin, spacing, a rotated direction for .vti),
// every voxel's value the pattern's.
TEST(Formats, FilesVtkWritesArePlacedAsVtkPlacesThem)
{
    if (!fixture(BRUME_VTK_FILES, "python3-vtk9")) GTEST_SKIP() << "python3-vtk9 is not installed: no VTK-written files";
    TempDir d;
    auto files = expected(BRUME_VTK_FILES);
    ASSERT_GE(files.size(), 17u);
    for (const auto& [name, m] : files) {
        SCOPED_TRACE(name);
        convertFile(std::string(BRUME_VTK_FILES) + "/" + name, d / "out.vdb", quiet());
        // VTK writes a MetaImage's spacing as float (2.0999999046325684 for 2.1): under 1e-7 per voxel
        // step, so under 1e-6 over the pattern's 4 steps; the rest are exact in double (1e-9).
        const bool meta = name.find(".mh") != std::string::npos;
        // VTK reads a MetaImage's Offset and matrix as they are; ITK, the format's owner, and 3D Slicer as
        // LPS, as brume does (then as RAS).
        expectPlaced(d / "out.vdb", meta ? lpsToRas(m) : m, 1.f, 0.f, meta ? 1e-6 : 1e-9);
    }
}

// Images whose extent starts at (3, -2, 5), not 0, as VTK writes them (legacy with DIMENSIONS and with an
// EXTENT line, .vti with WholeExtent and the piece's Extent): array point (i, j, k) where VTK's reader puts
// it, Origin + Direction (Spacing * (extent start + (i, j, k))). Exact in double but for the writers'
// decimals (VTK writes "0.7" and "3.6"; 1e-9 is far above that rounding and far below a voxel).
TEST(Formats, VtkExtentNotFromZeroIsPlacedByIt)
{
    if (!fixture(BRUME_VTK_FILES, "python3-vtk9")) GTEST_SKIP() << "python3-vtk9 is not installed: no VTK-written files";
    TempDir d;
    auto files = expected(BRUME_VTK_FILES, "extent.txt");
    ASSERT_EQ(files.size(), 4u);
    for (const auto& [name, m] : files) {
        SCOPED_TRACE(name);
        try {
            convertFile(std::string(BRUME_VTK_FILES) + "/" + name, d / "out.vdb", quiet());
        } catch (const Error& e) {
            ADD_FAILURE() << "VTK reads it; brume refuses it: " << e.what();
            continue;
        }
        expectPlaced(d / "out.vdb", m);
    }
}

TEST(Formats, DicomSeriesIsSortedPlacedAndRescaled)
{
    if (!fixture(BRUME_DICOM_FILES, "python3-pydicom")) GTEST_SKIP() << "python3-pydicom is not installed: no DICOM files";
    TempDir d;
    const std::string dir = BRUME_DICOM_FILES;
    auto files = expected(dir);
    std::string ct;
    std::ifstream(dir + "/ct-series.txt") >> ct;
    for (const auto& [name, m] : files) {
        SCOPED_TRACE(name);
        ConvertOptions o = quiet();
        if (name == "series") o.input.series = ct;  // the folder holds an MR series too
        convertFile(dir + "/" + name, d / "out.vdb", o);
        // Positions and directions are DICOM decimal strings of 10 significant digits: each off by up to
        // 5e-9 at these magnitudes (under 50 mm), the step between slices (from the first and last
        // positions) and the 4 steps across the pattern add to under 1e-7 mm.
        expectPlaced(d / "out.vdb", lpsToRas(m), 1.f, 0.f, 1e-7);  // expect.txt is in DICOM's LPS
    }
    // The folder's two series must be told apart; a gap refuses the series; an undecodable syntax is named.
    try {
        convertFile(dir + "/series", d / "x.vdb", quiet());
        FAIL() << "two series read as one";
    } catch (const IoError& e) {
        EXPECT_NE(std::string(e.what()).find("holds 2 series"), std::string::npos) << e.what();
    }
    try {
        convertFile(dir + "/gap", d / "x.vdb", quiet());
        FAIL() << "a series with a missing slice was read";
    } catch (const IoError& e) {
        EXPECT_NE(std::string(e.what()).find("not evenly spaced"), std::string::npos) << e.what();
    }
    if (access((dir + "/mpeg2.dcm").c_str(), F_OK) == 0) {
        try {
            convertFile(dir + "/mpeg2.dcm", d / "x.vdb", quiet());
            FAIL() << "an MPEG-2 image was read";
        } catch (const IoError& e) {
            EXPECT_NE(std::string(e.what()).find("MPEG2"), std::string::npos) << e.what();
        }
    }
}

// RT doses whose frames are not at 0, 2.5, ... mm along +z (dicom_files.py): oblique with offsets
// decreasing from 0, and axial with offsets that are the frames' z (absolute), decreasing and increasing.
// Each voxel (i, j, k) lies at frame k's first voxel, from PS3.3 C.8.8.3.2's definition of the offsets
// (doses.txt, in LPS), plus i row steps and j column steps, and holds the pattern's value there.
// Tolerance 1e-7 mm: the files' decimal strings have 10 significant digits (under 5e-9 mm each at these
// magnitudes), summed over the steps across the pattern.
TEST(Formats, DicomDoseFramesLieWhereTheirOffsetsPutThem)
{
    if (!fixture(BRUME_DICOM_FILES, "python3-pydicom")) GTEST_SKIP() << "python3-pydicom is not installed: no DICOM files";
    TempDir d;
    const std::string dir = BRUME_DICOM_FILES;
    std::ifstream in(dir + "/doses.txt");
    int doses = 0;
    for (std::string name; in >> name; ++doses) {
        SCOPED_TRACE(name);
        glm::dvec3 rowStep, colStep, frame[NZ];
        for (int c = 0; c < 3; ++c) in >> rowStep[c];
        for (int c = 0; c < 3; ++c) in >> colStep[c];
        for (int k = 0; k < NZ; ++k)
            for (int c = 0; c < 3; ++c) in >> frame[k][c];
        ASSERT_TRUE(in) << "doses.txt is short";
        convertFile(dir + "/" + name, d / "out.vdb", quiet());
        auto g = readGrid(d / "out.vdb");
        ASSERT_TRUE(g);
        EXPECT_EQ(g->activeVoxelCount(), openvdb::Index64(NX * NY * NZ));
        auto acc = g->getConstAccessor();
        for (int k = 0; k < NZ; ++k) {
            double worst = 0;  // per frame: the largest distance of a voxel from its place, and wrong values
            int wrong = 0;
            for (int j = 0; j < NY; ++j)
                for (int i = 0; i < NX; ++i) {
                    const glm::dvec3 lps = frame[k] + double(i) * rowStep + double(j) * colStep;
                    const openvdb::Vec3d ras(-lps.x, -lps.y, lps.z);  // brume's world is RAS
                    worst = std::max(worst, (g->transform().indexToWorld(openvdb::Vec3d(i, j, k)) - ras).length());
                    wrong += acc.getValue(g->transform().worldToIndexCellCentered(ras)) != pattern(i, j, k);
                }
            const openvdb::Vec3d first = g->transform().indexToWorld(openvdb::Vec3d(0, 0, k));
            EXPECT_LT(worst, 1e-7) << "frame " << k << ": its first voxel at RAS " << first << ", the standard puts it at LPS ("
                                   << frame[k].x << ", " << frame[k].y << ", " << frame[k].z << ")";
            EXPECT_EQ(wrong, 0) << "frame " << k << ": voxels whose place holds another value";
        }
    }
    EXPECT_EQ(doses, 3);
}

// pydicom's own test slices: one MR image in every transfer syntax GDCM decodes gives the same voxels as
// its uncompressed copy; a truncated copy is refused.
TEST(Formats, DicomTransferSyntaxesDecodeToTheSameImage)
{
    const std::string t = "/usr/lib/python3/dist-packages/pydicom/data/test_files/";
    if (access((t + "MR_small.dcm").c_str(), F_OK) != 0) {
        const char* ci = std::getenv("CI");
        if (ci && std::string(ci) == "true") FAIL() << "python3-pydicom's test files are missing and CI=true";
        GTEST_SKIP() << "python3-pydicom is not installed";
    }
    TempDir d;
    convertFile(t + "MR_small.dcm", d / "ref.vdb", quiet());
    auto ref = readGrid(d / "ref.vdb");
    for (const char* name : {"MR_small_implicit.dcm", "MR_small_bigendian.dcm", "MR_small_RLE.dcm", "MR_small_jpeg_ls_lossless.dcm",
                             "MR_small_jp2klossless.dcm"}) {
        SCOPED_TRACE(name);
        convertFile(t + name, d / "x.vdb", quiet());
        auto g = readGrid(d / "x.vdb");
        EXPECT_EQ(g->activeVoxelCount(), ref->activeVoxelCount());
        auto a = ref->getConstAccessor(), b = g->getConstAccessor();
        for (auto it = ref->cbeginValueOn(); it; ++it) ASSERT_EQ(b.getValue(it.getCoord()), *it) << it.getCoord();
        EXPECT_EQ(g->transform(), ref->transform());
    }
    EXPECT_THROW(convertFile(t + "MR_truncated.dcm", d / "x.vdb", quiet()), IoError);
}

// MetaImage as ITK writes it: TransformMatrix row a is the direction of index axis a; Offset the first
// voxel's centre; a big-endian MET_SHORT array in a detached file after a 16-byte header.
TEST(Formats, MetaImageTransformByteOrderAndHeaderSize)
{
    TempDir d;
    const double c = std::cos(0.4), s = std::sin(0.4);
    {
        std::ofstream h(d / "a.mhd");
        h << "ObjectType = Image\nNDims = 3\nDimSize = 4 3 5\nElementType = MET_SHORT\nElementSpacing = 0.5 2 0.25\n"
          << "Offset = 7 -8 9\nTransformMatrix = " << c << " " << s << " 0 " << -s << " " << c << " 0 0 0 1\n"
          << "BinaryDataByteOrderMSB = True\nHeaderSize = 16\nElementDataFile = a.dat\n";
        std::vector<unsigned char> bytes(16, 0xee);
        for (float v : patternData()) {
            int16_t x = int16_t(v);
            bytes.push_back(uint8_t(uint16_t(x) >> 8));
            bytes.push_back(uint8_t(x & 0xff));
        }
        writeBytes(d / "a.dat", bytes.data(), bytes.size());
    }
    convertFile(d / "a.mhd", d / "a.vdb", quiet());
    glm::dmat4 m(1.0);
    m[0] = glm::dvec4(c * 0.5, s * 0.5, 0, 0);
    m[1] = glm::dvec4(-s * 2, c * 2, 0, 0);
    m[2] = glm::dvec4(0, 0, 0.25, 0);
    m[3] = glm::dvec4(7, -8, 9, 1);
    // c and s were written with the stream's 6 digits: the expected matrix uses the same rounded values.
    m[0] = glm::dvec4(std::stod(std::to_string(c).substr(0, 8)) * 0.5, std::stod(std::to_string(s).substr(0, 8)) * 0.5, 0, 0);
    auto g = readGrid(d / "a.vdb");
    // ITK's physical space is LPS: as RAS, x and y negated.
    openvdb::Vec3d p = g->transform().indexToWorld(openvdb::Vec3d(1, 0, 0));
    EXPECT_NEAR(-p.x(), 7 + c * 0.5, 1e-6);  // 6 written digits
    EXPECT_NEAR(-p.y(), -8 + s * 0.5, 1e-6);
    openvdb::Vec3d q = g->transform().indexToWorld(openvdb::Vec3d(0, 1, 4));
    EXPECT_NEAR(-q.x(), 7 - s * 2, 1e-6);
    EXPECT_NEAR(-q.y(), -8 + c * 2, 1e-6);
    EXPECT_NEAR(q.z(), 9 + 4 * 0.25, 1e-12);
    EXPECT_EQ(g->getConstAccessor().getValue({3, 2, 4}), pattern(3, 2, 4));
    // The same data declared larger than the file: refused before reading.
    {
        std::ofstream h(d / "big.mhd");
        h << "ObjectType = Image\nNDims = 3\nDimSize = 4000 3000 5000\nElementType = MET_SHORT\nElementDataFile = a.dat\n";
    }
    try {
        convertFile(d / "big.mhd", d / "x.vdb", quiet());
        FAIL();
    } catch (const IoError& e) {
        EXPECT_NE(std::string(e.what()).find("more than its"), std::string::npos) << e.what();
    }
}

// Legacy VTK cell data sit at the cells' centres: half a spacing in from the points.
TEST(Formats, LegacyVtkCellDataAtCellCentres)
{
    TempDir d;
    {
        std::ofstream f(d / "cells.vtk");
        f << "# vtk DataFile Version 3.0\ncells\nASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 5 4 6\nORIGIN 1 2 3\n"
             "SPACING 0.5 1 2\nCELL_DATA 60\nSCALARS density float 1\nLOOKUP_TABLE default\n";
        for (float v : patternData()) f << v << "\n";
    }
    convertFile(d / "cells.vtk", d / "cells.vdb", quiet());
    glm::dmat4 m = glm::scale(glm::dmat4(1.0), glm::dvec3(0.5, 1, 2));
    m[3] = glm::dvec4(1.25, 2.5, 4, 1);
    expectPlaced(d / "cells.vdb", m);
    // Cut in its values: refused before reading (60 values cannot fit in 7 bytes), or with the count read
    // (the same 3 values padded with spaces to the length 60 values could take).
    {
        std::ofstream f(d / "cut.vtk");
        f << "# vtk DataFile Version 3.0\ncut\nASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 4 3 5\nPOINT_DATA 60\nSCALARS d float\n"
             "LOOKUP_TABLE default\n1 2 3\n";
    }
    try {
        convertFile(d / "cut.vtk", d / "x.vdb", quiet());
        FAIL();
    } catch (const IoError& e) {
        EXPECT_NE(std::string(e.what()).find("more than its 7 bytes"), std::string::npos) << e.what();
    }
    {
        std::ofstream f(d / "cut.vtk", std::ios::app);
        f << std::string(200, ' ') << "\n";
    }
    try {
        convertFile(d / "cut.vtk", d / "x.vdb", quiet());
        FAIL();
    } catch (const IoError& e) {
        EXPECT_NE(std::string(e.what()).find("ends after 3 of 60"), std::string::npos) << e.what();
    }
}

// Gaussian cube: tilted axes, the third axis fastest in the file, Bohr (positive counts) kept as the world
// unit, atoms listed by info; with a negative atom count, several orbitals per point of which the first is
// read; negative point counts mean Angstrom.
TEST(Formats, GaussianCubeTiltedAxesOrbitalsAndUnits)
{
    TempDir d;
    auto write = [&](const std::string& name, int atomsSign, int countSign, int orbitals) {
        std::ofstream f(d / name);
        f << "test cube\ngenerated by brume's tests\n";
        f << atomsSign * 2 << " -1.5 2.0 0.25\n";
        f << countSign * NX << " 0.4 0.1 0\n" << countSign * NY << " 0 0.5 0.2\n" << countSign * NZ << " 0.1 0 0.6\n";
        f << "8 8.0 0.0 0.0 0.0\n1 1.0 1.43 1.1 0.0\n";
        if (atomsSign < 0) f << orbitals << " 7 8\n";
        int col = 0;
        for (int i = 0; i < NX; ++i)
            for (int j = 0; j < NY; ++j)
                for (int k = 0; k < NZ; ++k)
                    for (int o = 0; o < orbitals; ++o) {
                        f << " " << (o == 0 ? pattern(i, j, k) : -99.0f);
                        if (++col % 6 == 0) f << "\n";
                    }
        f << "\n";
    };
    write("bohr.cube", 1, 1, 1);
    write("orbitals.cube", -1, -1, 2);
    glm::dmat4 m(1.0);
    m[0] = glm::dvec4(0.4, 0.1, 0, 0);
    m[1] = glm::dvec4(0, 0.5, 0.2, 0);
    m[2] = glm::dvec4(0.1, 0, 0.6, 0);
    m[3] = glm::dvec4(-1.5, 2.0, 0.25, 1);
    for (const char* name : {"bohr.cube", "orbitals.cube"}) {
        SCOPED_TRACE(name);
        convertFile(d / name, d / "c.vdb", quiet());
        expectPlaced(d / "c.vdb", m);
    }
    std::vector<std::string> info = describeInput(d / "bohr.cube", quiet());
    std::string all;
    for (const std::string& l : info) all += l + "\n";
    EXPECT_NE(all.find("units: Bohr"), std::string::npos) << all;
    EXPECT_NE(all.find("atom 2: Z 1, charge 1, at 1.43 1.1 0 Bohr"), std::string::npos) << all;
    info = describeInput(d / "orbitals.cube", quiet());
    all.clear();
    for (const std::string& l : info) all += l + "\n";
    EXPECT_NE(all.find("units: Angstrom"), std::string::npos) << all;
    EXPECT_NE(all.find("2 orbitals per point"), std::string::npos) << all;
    {
        std::ofstream f(d / "short.cube");
        f << "a\nb\n1 0 0 0\n4 1 0 0\n3 0 1 0\n5 0 0 1\n1 1 0 0 0\n1 2 3\n";
    }
    EXPECT_THROW(convertFile(d / "short.cube", d / "x.vdb", quiet()), IoError);
}

// Raw arrays with a header to skip, a spacing per axis and an origin.
TEST(Formats, RawWithHeaderSpacingAndOrigin)
{
    TempDir d;
    std::vector<unsigned char> bytes(100, 7);
    std::vector<float> data = patternData();
    bytes.insert(bytes.end(), reinterpret_cast<unsigned char*>(data.data()), reinterpret_cast<unsigned char*>(data.data() + data.size()));
    writeBytes(d / "h.bin", bytes.data(), bytes.size());
    ConvertOptions o = quiet();
    o.input.dims[0] = NX;
    o.input.dims[1] = NY;
    o.input.dims[2] = NZ;
    o.input.type = "f32";
    o.input.headerBytes = 100;
    o.input.spacing[0] = 0.25;
    o.input.spacing[1] = 0.5;
    o.input.spacing[2] = 3;
    o.input.hasOrigin = true;
    o.input.origin[0] = -4;
    o.input.origin[1] = 5;
    o.input.origin[2] = 6.5;
    convertFile(d / "h.bin", d / "h.vdb", o);
    glm::dmat4 m = glm::scale(glm::dmat4(1.0), glm::dvec3(0.25, 0.5, 3));
    m[3] = glm::dvec4(-4, 5, 6.5, 1);
    expectPlaced(d / "h.vdb", m);
    o.input.headerBytes = 101;  // one byte too many: the sizes no longer agree
    EXPECT_THROW(convertFile(d / "h.bin", d / "x.vdb", o), IoError);
}
