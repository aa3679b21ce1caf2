// Files read wrongly or refused wrongly (issue 28): each test writes the kind of file real tools write
// (FSL's gzipped float NIfTI, a NanoVDB of a rotated scan, a CT through .vdb, VTK's version 1.0 files, a
// NRRD with spacings in a space, a file of several grids of one name, DICOM without its preamble, a cine)
// and checks it reads as the format's specification says, or is refused saying why.
#include "brume/convert/convert.h"
#include "brume/core/error.h"
#include "brume/render/renderer.h"
#include "brume/render/reslice.h"
#include "brume/scene/camera.h"
#include "brume/volume/volume.h"
#include "test_files.h"

#include <gtest/gtest.h>
#include <nifti/nifti1.h>
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <string>
#include <unistd.h>
#include <vector>

using namespace brume;
using namespace brume::testfiles;

namespace {

ConvertOptions quiet()
{
    ConvertOptions o;
    o.quiet = true;
    return o;
}

void gzipFile(const std::string& from, const std::string& to)
{
    std::ifstream in(from, std::ios::binary);
    std::vector<char> b((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    gzFile g = gzopen(to.c_str(), "wb9");
    ASSERT_TRUE(g);
    ASSERT_EQ(gzwrite(g, b.data(), unsigned(b.size())), int(b.size()));
    gzclose(g);
}

// A frame of the volume (the default look's camera over its box, a transfer function or an isovalue in
// the scan's own units), as render makes it.
Image frameOf(const Volume& vol, const MediumDesc& md, int w = 48, int h = 40)
{
    glm::dvec3 lo, hi;
    vol.densityBoundsWorld(true, lo, hi);
    Camera cam = frameBox(lo, hi, CameraType::Perspective, 40.0, w, h);
    cam.prepare();
    IntegratorDesc integ;
    FilmDesc film;
    RenderOptions opts;
    opts.threads = 1;
    RenderStats stats;
    return renderFrame(cam, LoadedScene::single(&vol, md, {}, integ), film, opts, stats);
}

bool sameImage(const Image& a, const Image& b)
{
    return a.width == b.width && a.height == b.height && a.rgba == b.rgba;
}

// Something is drawn: not every pixel transparent.
size_t drawnPixels(const Image& img)
{
    size_t n = 0;
    for (size_t i = 3; i < img.rgba.size(); i += 4) n += img.rgba[i] > 0.f;
    return n;
}

} // namespace

// FSL writes its float outputs (FA maps, statistics) as gzipped NIfTI-1; ANALYZE-style pairs come gzipped
// too. Each reads to the same voxels and placement as the uncompressed file.
TEST(Readers, GzippedFloatNiftiAndGzippedPairsRead)
{
    TempDir d;
    nifti_1_header h = niftiHeader(DT_FLOAT32, 32);
    std::vector<float> data = patternData();
    for (float& v : data) v *= 0.01f;  // an FA map's values
    writeNifti(d / "fa.nii", h, data.data(), data.size() * 4);
    gzipFile(d / "fa.nii", d / "fa.nii.gz");
    // The pair: header (magic ni1, vox_offset 0) and image, each gzipped.
    nifti_1_header ph = h;
    std::memcpy(ph.magic, "ni1\0", 4);
    ph.vox_offset = 0;
    writeBytes(d / "pair.hdr", &ph, sizeof ph);
    writeBytes(d / "pair.img", data.data(), data.size() * 4);
    gzipFile(d / "pair.hdr", d / "pair.hdr.gz");
    gzipFile(d / "pair.img", d / "pair.img.gz");
    std::remove((d / "pair.hdr").c_str());
    std::remove((d / "pair.img").c_str());
    const Volume ref = readVolume(d / "fa.nii", "", InputOptions{});
    for (const char* name : {"fa.nii.gz", "pair.hdr.gz", "pair.img.gz"}) {
        SCOPED_TRACE(name);
        EXPECT_EQ(inputFormat(d / name, ""), "nifti");
        const Volume v = readVolume(d / name, "", InputOptions{});
        EXPECT_EQ(v.worldFromIndex, ref.worldFromIndex);
        for (int k = 0; k < NZ; ++k)
            for (int j = 0; j < NY; ++j)
                for (int i = 0; i < NX; ++i) EXPECT_EQ(v.tree.valueAt({i, j, k}), pattern(i, j, k) * 0.01f);
    }
}

namespace {

// A NIfTI of the pattern placed by an sform that rotates (about two axes), scales each axis differently
// and translates.
void writeRotatedNifti(const std::string& path, const std::vector<float>& data, glm::dmat4& worldFromIndex)
{
    nifti_1_header h = niftiHeader(DT_FLOAT32, 32);
    const double a = 0.5, b = 0.3;
    const glm::dmat3 rz(std::cos(a), std::sin(a), 0, -std::sin(a), std::cos(a), 0, 0, 0, 1);
    const glm::dmat3 rx(1, 0, 0, 0, std::cos(b), std::sin(b), 0, -std::sin(b), std::cos(b));
    const glm::dmat3 m = rx * rz * glm::dmat3(2.0, 0, 0, 0, 3.0, 0, 0, 0, 4.0);
    const double t[3] = {10, -5, 7};
    h.sform_code = 1;
    for (int r = 0; r < 3; ++r) {
        float* row = r == 0 ? h.srow_x : r == 1 ? h.srow_y : h.srow_z;
        for (int c = 0; c < 3; ++c) row[c] = float(m[c][r]);
        row[3] = float(t[r]);
    }
    worldFromIndex = glm::dmat4(1.0);
    for (int r = 0; r < 3; ++r) {
        const float* row = r == 0 ? h.srow_x : r == 1 ? h.srow_y : h.srow_z;
        for (int c = 0; c < 4; ++c) worldFromIndex[c][r] = double(row[c]);
    }
    writeNifti(path, h, data.data(), data.size() * 4);
}

} // namespace

// A rotated, non-uniformly scaled, translated volume written as .vdb and .nvdb: both read back to the same
// placement as the scan (world box, voxel size: the .nvdb's matrix is not transposed) and the same frame,
// bit for bit.
TEST(Readers, NanoVdbKeepsARotatedAnisotropicPlacement)
{
    TempDir d;
    glm::dmat4 m;
    writeRotatedNifti(d / "rot.nii", patternData(), m);
    convertFile(d / "rot.nii", d / "rot.vdb", quiet());
    convertFile(d / "rot.nii", d / "rot.nvdb", quiet());
    const Volume scan = readVolume(d / "rot.nii", "", InputOptions{});
    for (const char* name : {"rot.vdb", "rot.nvdb"}) {
        SCOPED_TRACE(name);
        const Volume v = readVolume(d / name, "", InputOptions{});
        // The sform's floats, through OpenVDB's double transform: equal to 1e-12 of these sizes.
        for (int c = 0; c < 4; ++c)
            for (int r = 0; r < 3; ++r) EXPECT_NEAR(v.worldFromIndex[c][r], m[c][r], 1e-12) << c << " " << r;
        for (int k = 0; k < 3; ++k) EXPECT_NEAR(v.voxelSize[k], 2.0 + k, 1e-6);  // float sform entries
        glm::dvec3 lo, hi, slo, shi;
        v.densityBoundsWorld(true, lo, hi);
        scan.densityBoundsWorld(true, slo, shi);
        for (int k = 0; k < 3; ++k) {
            EXPECT_NEAR(lo[k], slo[k], 1e-12);
            EXPECT_NEAR(hi[k], shi[k], 1e-12);
        }
    }
    MediumDesc md;
    md.sigmaA = glm::dvec3(0.02);
    md.emission = glm::dvec3(0.01);
    md.coefficientsGiven = true;
    const Image fromVdb = frameOf(readVolume(d / "rot.vdb", "", InputOptions{}), md);
    const Image fromNvdb = frameOf(readVolume(d / "rot.nvdb", "", InputOptions{}), md);
    EXPECT_GT(drawnPixels(fromVdb), size_t(100));
    EXPECT_TRUE(sameImage(fromVdb, fromNvdb));
    EXPECT_TRUE(sameImage(fromVdb, frameOf(scan, md)));
}

namespace {

// A CT-like scan in Hounsfield units: air -1024 around a body of soft tissue (40), lungs (-800) and bone
// (1200), 12 x 10 x 8 voxels.
std::vector<float> ctData(int n[3])
{
    n[0] = 12;
    n[1] = 10;
    n[2] = 8;
    std::vector<float> v;
    for (int k = 0; k < n[2]; ++k)
        for (int j = 0; j < n[1]; ++j)
            for (int i = 0; i < n[0]; ++i) {
                const bool body = i > 0 && i < 11 && j > 0 && j < 9 && k > 0 && k < 7;
                const bool lung = body && i > 2 && i < 6 && j > 2 && j < 7;
                const bool bone = body && i > 7 && j > 3;
                v.push_back(!body ? -1024.f : lung ? -800.f : bone ? 1200.f : 40.f);
            }
    return v;
}

} // namespace

// A CT through .vdb and .nvdb renders, slices and isosurfaces exactly as the CT itself: values below 0 are
// kept (the scan's minimum is the grid's background, its empty value), read back with their offset.
TEST(Readers, ScanValuesBelowZeroSurviveVdbAndNanoVdb)
{
    TempDir d;
    int n[3];
    std::vector<float> data = ctData(n);
    nifti_1_header h = niftiHeader(DT_FLOAT32, 32);
    h.dim[1] = short(n[0]);
    h.dim[2] = short(n[1]);
    h.dim[3] = short(n[2]);
    writeNifti(d / "ct.nii", h, data.data(), data.size() * 4);
    const ConvertReport r = convertFile(d / "ct.nii", d / "ct.vdb", quiet());
    convertFile(d / "ct.nii", d / "ct.nvdb", quiet());
    bool said = false;
    for (const std::string& note : r.notes) said = said || note.find("values below 0 kept (down to -1024") != std::string::npos;
    EXPECT_TRUE(said) << "convert says nothing of the values below 0";
    InputOptions values;
    values.keepNegative = true;
    const Volume scan = readVolume(d / "ct.nii", "", values);
    EXPECT_EQ(scan.valueOffset, -1024.0);
    MediumDesc tf, iso;
    TransferFunction soft;
    ASSERT_TRUE(transferPreset("CT-Soft-Tissue", soft));
    tf.transfer = soft;
    IsoSurface s;
    s.value = -500.0;  // between air and lung: below 0, in Hounsfield units
    iso.isosurfaces.push_back(s);
    const Image scanTf = frameOf(scan, tf), scanIso = frameOf(scan, iso);
    EXPECT_GT(drawnPixels(scanTf), size_t(100));
    EXPECT_GT(drawnPixels(scanIso), size_t(100));
    for (const char* name : {"ct.vdb", "ct.nvdb"}) {
        SCOPED_TRACE(name);
        const Volume v = readVolume(d / name, "", values);
        EXPECT_EQ(v.valueOffset, -1024.0);
        EXPECT_EQ(v.sanitized.total(), 0u);
        // Every voxel's true value, the lungs' -800 included.
        for (int k = 0; k < n[2]; ++k)
            for (int j = 0; j < n[1]; ++j)
                for (int i = 0; i < n[0]; ++i)
                    ASSERT_EQ(v.tree.valueAt({i, j, k}) + v.valueOffset, data[size_t((k * n[1] + j) * n[0] + i)]) << i << " " << j << " " << k;
        EXPECT_TRUE(sameImage(frameOf(v, tf), scanTf));
        EXPECT_TRUE(sameImage(frameOf(v, iso), scanIso));
        const SliceView sv = axisView(v, 2, 3.5 * 2.1, 0.0);
        EXPECT_EQ(resample(v, Filter::Trilinear, sv), resample(scan, Filter::Trilinear, axisView(scan, 2, 3.5 * 2.1, 0.0)));
    }
    // As a density (no transfer function): values below 0 are 0, the outside empty.
    const Volume density = readVolume(d / "ct.vdb", "", InputOptions{});
    EXPECT_EQ(density.valueOffset, 0.0);
    EXPECT_EQ(density.tree.valueAt({4, 4, 4}), 0.f);  // lung
    EXPECT_EQ(density.tree.valueAt({9, 6, 3}), 1200.f);
    EXPECT_EQ(density.tree.valueAt({-5, -5, -5}), 0.f);
}

// VTK's own example data (ironProt.vtk and the like) is legacy VTK of version 1.0: blank lines between
// the header's lines and ASPECT_RATIO for the spacing.
TEST(Readers, LegacyVtkVersion1Reads)
{
    TempDir d;
    {
        std::ofstream f(d / "old.vtk");
        f << "# vtk DataFile Version 1.0\nironProt.vtk\nASCII\n\nDATASET STRUCTURED_POINTS\nDIMENSIONS " << NX << " " << NY << " "
          << NZ << "\nORIGIN 1 2 3\nASPECT_RATIO 0.5 0.25 2\n\nPOINT_DATA " << NX * NY * NZ
          << "\nSCALARS scalars unsigned_char\nLOOKUP_TABLE default\n";
        for (float v : patternData()) f << int(v) % 256 << (int(v) % 7 == 0 ? "\n" : " ");
        f << "\n";
    }
    const Volume v = readVolume(d / "old.vtk", "", InputOptions{});
    EXPECT_EQ(v.worldFromIndex[0][0], 0.5);
    EXPECT_EQ(v.worldFromIndex[1][1], 0.25);
    EXPECT_EQ(v.worldFromIndex[2][2], 2.0);
    EXPECT_EQ(v.worldFromIndex[3], glm::dvec4(1, 2, 3, 1));
    for (int k = 0; k < NZ; ++k)
        for (int j = 0; j < NY; ++j)
            for (int i = 0; i < NX; ++i) EXPECT_EQ(v.tree.valueAt({i, j, k}), float(int(pattern(i, j, k)) % 256));
}

// VTK's example head data: a NRRD naming its space, with per-axis spacings but no space directions: the
// spacings run along the space's axes (as teem and VTK read it), then the space as RAS (dense.h).
TEST(Readers, NrrdSpacingsInANamedSpace)
{
    TempDir d;
    {
        std::ofstream f(d / "head.nhdr");
        f << "NRRD0004\ntype: float\ndimension: 3\nspace: right-anterior-superior\nsizes: " << NX << " " << NY << " " << NZ
          << "\nspacings: 0.5 0.75 1.5\nspace origin: (10,20,30)\nendian: little\nencoding: raw\ndata file: head.raw\n";
        const std::vector<float> data = patternData();
        writeBytes(d / "head.raw", data.data(), data.size() * 4);
    }
    const Volume v = readVolume(d / "head.nhdr", "", InputOptions{});
    EXPECT_EQ(v.worldFromIndex[0], glm::dvec4(0.5, 0, 0, 0));
    EXPECT_EQ(v.worldFromIndex[1], glm::dvec4(0, 0.75, 0, 0));
    EXPECT_EQ(v.worldFromIndex[2], glm::dvec4(0, 0, 1.5, 0));
    EXPECT_EQ(v.worldFromIndex[3], glm::dvec4(10, 20, 30, 1));
    EXPECT_EQ(v.tree.valueAt({3, 2, 4}), pattern(3, 2, 4));
}

// Three grids all named 'density' in one file (real files hold such): the first is read with a note that
// says how to reach the others, and --grid #I reads the I-th grid as brume info numbers them (OpenVDB's
// own order, which vdb_print shows too: by name, not the order they were written in).
TEST(Readers, GridsOfOneNameArePickedByIndex)
{
    TempDir d;
    openvdb::initialize();
    openvdb::GridPtrVec grids;
    for (int g = 0; g < 4; ++g) {
        auto grid = openvdb::FloatGrid::create(0.f);
        grid->setName(g == 1 ? "other" : "density");
        grid->tree().setValue(openvdb::Coord(g, 0, 0), float(g + 1));  // grid g: value g + 1 at (g, 0, 0)
        grids.push_back(grid);
    }
    openvdb::io::File(d / "same.vdb").write(grids);
    const std::vector<GridInfo> listed = inspectFile(d / "same.vdb");
    ASSERT_EQ(listed.size(), 4u);
    std::vector<size_t> named;
    for (size_t i = 0; i < listed.size(); ++i)
        if (listed[i].name == "density") named.push_back(i);
    ASSERT_EQ(named.size(), 3u);
    const Volume first = loadVolume(d / "same.vdb", "density");
    bool noted = false;
    const std::string list = "(#" + std::to_string(named[0]) + ", #" + std::to_string(named[1]) + ", #" + std::to_string(named[2]) + ")";
    for (const std::string& n : first.notes) noted = noted || n.find("3 grids are named 'density' " + list) != std::string::npos;
    EXPECT_TRUE(noted) << "no note of the other grids named 'density' " << list;
    // Each index reads its grid: the one whose single voxel info places where that grid was written.
    std::vector<int> seen;
    for (size_t i = 0; i < listed.size(); ++i) {
        const Volume v = loadVolume(d / "same.vdb", "#" + std::to_string(i));
        EXPECT_EQ(v.gridName, listed[i].name);
        const int g = int(listed[i].indexMin[0]);
        EXPECT_EQ(v.tree.valueAt({g, 0, 0}), float(g + 1)) << i;
        seen.push_back(g);
    }
    std::sort(seen.begin(), seen.end());
    EXPECT_EQ(seen, (std::vector<int>{0, 1, 2, 3}));  // every grid reachable
    try {
        loadVolume(d / "same.vdb", "#4");
        FAIL() << "a grid index past the file's grids was read";
    } catch (const IoError& e) {
        EXPECT_NE(std::string(e.what()).find("no grid #4"), std::string::npos) << e.what();
    }
}

// A thin volume (one sagittal slice) is seen face on by the default camera, and sliced face on by default.
TEST(Readers, ThinVolumeIsSeenFaceOn)
{
    EXPECT_EQ(viewAxis({0, 0, 0}, {10, 10, 8}), 2);   // an ordinary box: along z
    EXPECT_EQ(viewAxis({0, 0, 0}, {1, 470, 400}), 0);  // one sagittal slice
    EXPECT_EQ(viewAxis({0, 0, 0}, {470, 1, 400}), 1);  // one coronal slice
    EXPECT_EQ(viewAxis({0, 0, 0}, {470, 400, 1}), 2);  // one axial slice
    const Camera c = frameBox({0, 0, 0}, {1, 470, 400}, CameraType::Perspective, 40.0, 64, 48);
    EXPECT_GT(c.eye.x, 400.0);  // on +x, looking along -x
    EXPECT_EQ(c.up, glm::dvec3(0, 0, 1));
}

namespace {

// The DICOM files dicom_files.py writes; without them (python3-pydicom missing) a skip, except under CI.
bool dicomFiles()
{
    if (access((std::string(BRUME_DICOM_FILES) + "/raw.dcm").c_str(), F_OK) == 0) return true;
    const char* ci = std::getenv("CI");
    if (ci && std::string(ci) == "true") ADD_FAILURE() << BRUME_DICOM_FILES << "/raw.dcm was not made (python3-pydicom?) and CI=true";
    return false;
}

} // namespace

// DICOM files as older archives hold them: raw implicit little endian with no preamble and no "DICM"
// (dicom_files.py writes the pattern so, beside a copy with the preamble): the same voxels and placement.
TEST(Readers, DicomWithoutPreambleReads)
{
    if (!dicomFiles()) GTEST_SKIP() << "no DICOM files (python3-pydicom is not installed)";
    const std::string dir = BRUME_DICOM_FILES;
    const Volume raw = readVolume(dir + "/raw.dcm", "", InputOptions{});
    const Volume meta = readVolume(dir + "/with-preamble.dcm", "", InputOptions{});
    EXPECT_EQ(raw.worldFromIndex, meta.worldFromIndex);
    for (int j = 0; j < NY; ++j)
        for (int i = 0; i < NX; ++i) EXPECT_EQ(raw.tree.valueAt({i, j, 0}), pattern(i, j, 0));
    InputOptions from;
    from.from = "dicom";
    // A folder of them (--from dicom): the series, its step the slices' 2.5 mm.
    const Volume folder = readVolume(dir + "/rawfolder", "", from);
    for (int c : {0, 1, 3}) EXPECT_EQ(folder.worldFromIndex[c], meta.worldFromIndex[c]);
    EXPECT_EQ(folder.worldFromIndex[2], glm::dvec4(0, 0, 2.5, 0));
    EXPECT_EQ(folder.tree.valueAt({1, 2, 2}), pattern(1, 2, 2));
}

// A cine (frames in time: Frame Increment Pointer = Frame Time) is refused as a time series, not read as a
// volume whose slice step is the frame time.
TEST(Readers, DicomCineIsRefused)
{
    if (!dicomFiles()) GTEST_SKIP() << "no DICOM files (python3-pydicom is not installed)";
    const std::string dir = BRUME_DICOM_FILES;
    for (const char* name : {"cine.dcm", "cine2.dcm"}) {  // 4 frames by Frame Time; 2 by Frame Time Vector
        try {
            readVolume(dir + "/" + name, "", InputOptions{});
            ADD_FAILURE() << name << ": a cine was read as a volume";
        } catch (const IoError& e) {
            EXPECT_NE(std::string(e.what()).find("time series (" + std::string(name[4] == '2' ? "2" : "4") + " frames"), std::string::npos)
                << e.what();
        }
    }
}

namespace {

// An asymmetric phantom in patient coordinates (RAS, mm): voxel centres at x = -9.5 .. 9.5, y = -11.5 ..
// 11.5, z = -7.5 .. 7.5 (20 x 24 x 16), value 10, plus 100 in the patient's left-anterior-superior corner,
// 50 on the right-posterior side, 20 at the feet.
float phantom(double x, double y, double z)
{
    return 10.f + (x < -5 && y > 6 && z > 4 ? 100.f : 0.f) + (x > 5 && y < -6 ? 50.f : 0.f) + (z < -5 ? 20.f : 0.f);
}

} // namespace

// One convention for every format: the phantom written in RAS (NIfTI), in LPS (a DICOM series of axial
// slices, dicom_files.py) and in LPS with permuted axes (NRRD) reads to the same world and the same slices,
// and the slices are shown as 3D Slicer shows them (radiological): axial with the patient's left on the
// image's right and anterior at the top; coronal left on the right, superior up; sagittal anterior on the
// left, superior up.
TEST(Readers, SlicesFollowOnePatientConventionInEveryFormat)
{
    TempDir d;
    {
        nifti_1_header h = niftiHeader(DT_FLOAT32, 32);
        h.dim[1] = 20;
        h.dim[2] = 24;
        h.dim[3] = 16;
        h.sform_code = 1;
        const float rows[3][4] = {{1, 0, 0, -9.5f}, {0, 1, 0, -11.5f}, {0, 0, 1, -7.5f}};
        std::memcpy(h.srow_x, rows[0], 16);
        std::memcpy(h.srow_y, rows[1], 16);
        std::memcpy(h.srow_z, rows[2], 16);
        std::vector<float> v;
        for (int k = 0; k < 16; ++k)
            for (int j = 0; j < 24; ++j)
                for (int i = 0; i < 20; ++i) v.push_back(phantom(-9.5 + i, -11.5 + j, -7.5 + k));
        writeNifti(d / "ras.nii", h, v.data(), v.size() * 4);
    }
    {
        // LPS, axis 0 along S, axis 1 along L, axis 2 along A: LPS = (-9.5, 11.5, -7.5) + a (0,0,1) + b (1,0,0)
        // + c (0,-1,0), so RAS x = 9.5 - b, y = c - 11.5, z = -7.5 + a.
        std::ofstream f(d / "lps.nhdr");
        f << "NRRD0004\ntype: float\ndimension: 3\nspace: left-posterior-superior\nsizes: 16 20 24\n"
          << "space directions: (0,0,1) (1,0,0) (0,-1,0)\nspace origin: (-9.5,11.5,-7.5)\nendian: little\nencoding: raw\n"
          << "data file: lps.raw\n";
        std::vector<float> v;
        for (int c = 0; c < 24; ++c)
            for (int b = 0; b < 20; ++b)
                for (int a = 0; a < 16; ++a) v.push_back(phantom(9.5 - b, c - 11.5, -7.5 + a));
        writeBytes(d / "lps.raw", v.data(), v.size() * 4);
    }
    std::vector<std::string> files = {d / "ras.nii", d / "lps.nhdr"};
    const std::string dicom = std::string(BRUME_DICOM_FILES) + "/phantom";
    if (access(dicom.c_str(), F_OK) == 0) files.push_back(dicom);
    else {
        const char* ci = std::getenv("CI");
        if (ci && std::string(ci) == "true") ADD_FAILURE() << dicom << " was not made and CI=true";
    }
    std::vector<float> ref[3];
    for (const std::string& file : files) {
        SCOPED_TRACE(file);
        const Volume v = readVolume(file, "", InputOptions{});
        const double at[3] = {-7.5, 8.5, 6.5};  // through the left-anterior-superior marker
        for (int a = 0; a < 3; ++a) {
            const SliceView s = axisView(v, a, at[a], 0.0);
            // Voxel centres land on pixel centres (1 mm pixels over a box of whole voxels): nearest is exact.
            const std::vector<float> img = resample(v, Filter::Nearest, s);
            ASSERT_EQ(s.width, a == 0 ? 24 : 20);
            ASSERT_EQ(s.height, a == 2 ? 24 : 16);
            auto px = [&](int i, int j) { return img[size_t(j) * size_t(s.width) + size_t(i)]; };
            const int w = s.width - 1;
            if (a == 2) {  // axial: the marker (left, anterior) top right; the right-posterior side bottom left
                EXPECT_EQ(px(w, 0), 110.f);
                EXPECT_EQ(px(0, 0), 10.f);
                EXPECT_EQ(px(0, s.height - 1), 60.f);
            } else if (a == 1) {  // coronal: the marker (left, superior) top right, the feet at the bottom
                EXPECT_EQ(px(w, 0), 110.f);
                EXPECT_EQ(px(0, 0), 10.f);
                EXPECT_EQ(px(w, s.height - 1), 30.f);
            } else {  // sagittal: the marker (anterior, superior) top left
                EXPECT_EQ(px(0, 0), 110.f);
                EXPECT_EQ(px(w, 0), 10.f);
            }
            if (ref[a].empty()) ref[a] = img;
            else EXPECT_EQ(img, ref[a]) << "axis " << a;
        }
    }
}
