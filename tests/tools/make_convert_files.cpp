// make_convert_files OUTDIR: good and bad inputs for `brume convert`, one file per case, for
// tests/convert_bad.sh. Good files are made from the formats' specifications (tests/convert/test_files.h);
// each bad one breaks one thing.
#include "../convert/test_files.h"

#include <cmath>
#include <cstring>
#include <cstdio>
#include <limits>
#include <random>

using namespace brume::testfiles;

namespace {

std::string gDir;
std::string at(const std::string& f) { return gDir + "/" + f; }

std::vector<unsigned char> bytesOf(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    return std::vector<unsigned char>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}
void cut(const std::string& from, const std::string& to, size_t n)
{
    auto b = bytesOf(at(from));
    writeBytes(at(to), b.data(), std::min(n, b.size()));
}
void text(const std::string& f, const std::string& t) { writeBytes(at(f), t.data(), t.size()); }

} // namespace

int main(int argc, char** argv)
{
    if (argc != 2) {
        std::fprintf(stderr, "usage: make_convert_files OUTDIR\n");
        return 2;
    }
    gDir = argv[1];
    std::vector<float> data = patternData();
    nifti_1_header h = niftiHeader(DT_FLOAT32, 32);
    writeNifti(at("good.nii"), h, data.data(), data.size() * 4);
    cut("good.nii", "nifti-truncated.nii", 352 + 100);
    cut("good.nii", "nifti-header-cut.nii", 200);
    nifti_1_header c = niftiHeader(DT_COMPLEX64, 64);
    writeNifti(at("nifti-unknown-type.nii"), c, data.data(), data.size() * 4);
    nifti_1_header t = h;
    t.dim[0] = 4;
    t.dim[4] = 2;
    std::vector<float> two = data;
    two.insert(two.end(), data.begin(), data.end());
    writeNifti(at("nifti-4d.nii"), t, two.data(), two.size() * 4);
    std::vector<float> nan = data;
    nan[7] = std::numeric_limits<float>::quiet_NaN();
    nan[9] = std::numeric_limits<float>::infinity();
    writeNifti(at("nifti-nan.nii"), h, nan.data(), nan.size() * 4);

    const std::string nrrd = "NRRD0004\ntype: float\ndimension: 3\nsizes: 4 3 5\nencoding: raw\nendian: little\n\n";
    {
        std::string f = nrrd;
        f.append(reinterpret_cast<const char*>(data.data()), data.size() * 4);
        text("good.nrrd", f);
        text("nrrd-truncated.nrrd", f.substr(0, f.size() - 20));
    }
    {
        std::string f = "NRRD0004\ntype: float\ndimension: 3\nsizes: 40 30 50\nencoding: raw\nendian: little\n\n";
        f.append(reinterpret_cast<const char*>(data.data()), data.size() * 4);
        text("nrrd-sizes-disagree.nrrd", f);
    }
    text("nrrd-bad-header.nrrd", "NRRD0004\ntype: quaternion\ndimension: 3\nsizes: 4 3 5\n\n");
    {  // 10.8 GB declared over 1000 bytes of "gzip" data: refused before anything is allocated
        std::mt19937 r(5);
        std::string f = "NRRD0004\ntype: float\ndimension: 3\nsizes: 3000 3000 300\nencoding: gzip\nendian: little\n\n";
        for (int i = 0; i < 1000; ++i) f += char(r());
        text("nrrd-declares-too-much.nrrd", f);
    }

    const int n[3] = {NX, NY, NZ}, zero[3] = {0, 0, 0}, xyz[3] = {1, 2, 3};
    const float cell[6] = {2.4f, 3.0f, 5.5f, 90, 90, 90}, origin[3] = {0, 0, 0};
    auto m = mrcHeader(2, n, zero, xyz, cell, origin);
    m.insert(m.end(), reinterpret_cast<unsigned char*>(data.data()), reinterpret_cast<unsigned char*>(data.data() + data.size()));
    writeBytes(at("good.mrc"), m.data(), m.size());
    cut("good.mrc", "mrc-truncated.mrc", m.size() - 10);
    cut("good.mrc", "mrc-header-cut.mrc", 600);
    auto cm = mrcHeader(3, n, zero, xyz, cell, origin);
    cm.resize(1024 + data.size() * 8);
    writeBytes(at("mrc-complex-mode.mrc"), cm.data(), cm.size());
    std::mt19937 rng(3);
    std::vector<unsigned char> noise(4096);
    for (auto& b : noise) b = static_cast<unsigned char>(rng());
    writeBytes(at("mrc-random-bytes.map"), noise.data(), noise.size());

    std::vector<unsigned char> raw(NX * NY * NZ * 2 - 3, 7);
    writeBytes(at("raw-size-mismatch.raw"), raw.data(), raw.size());

    text("mesh-no-triangles.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
    text("mesh-nan-vertex.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n");
    writeBytes(at("mesh-garbage.ply"), noise.data(), noise.size());
    text("mesh-empty.stl", "");
    writeBytes(at("nvdb-garbage.nvdb"), noise.data(), noise.size());
    text("unknown-extension.xyz", "1 2 3\n");

    // The scientific formats: a good file of each, then each broken one way.
    const std::string mhd = "ObjectType = Image\nNDims = 3\nDimSize = 4 3 5\nElementType = MET_FLOAT\nElementSpacing = 1 1 1\n";
    {
        std::string f = mhd + "ElementDataFile = LOCAL\n";
        f.append(reinterpret_cast<const char*>(data.data()), data.size() * 4);
        text("good.mha", f);
        text("metaimage-truncated.mha", f.substr(0, f.size() - 9));
    }
    text("metaimage-declares-too-much.mha", "ObjectType = Image\nNDims = 3\nDimSize = 60000 60000 60000\nElementType = MET_FLOAT\n"
                                            "CompressedData = True\nElementDataFile = LOCAL\n" + std::string(100, 'x'));
    text("metaimage-bad-type.mhd", mhd.substr(0, mhd.find("MET_FLOAT")) + "MET_FLOAT_ARRAY\nElementDataFile = good.raw\n");
    text("metaimage-missing-data.mhd", mhd + "ElementDataFile = no-such.raw\n");
    const std::string vtkHead = "# vtk DataFile Version 3.0\ntest\nBINARY\nDATASET STRUCTURED_POINTS\nDIMENSIONS 4 3 5\n"
                                "ORIGIN 0 0 0\nSPACING 1 1 1\nPOINT_DATA 60\nSCALARS d float 1\nLOOKUP_TABLE default\n";
    {
        std::string f = vtkHead;
        for (float v : data) {  // big-endian, as the format says
            uint32_t u;
            std::memcpy(&u, &v, 4);
            for (int b = 3; b >= 0; --b) f += char((u >> (8 * b)) & 0xff);
        }
        text("good.vtk", f);
        text("vtk-truncated.vtk", f.substr(0, f.size() - 5));
    }
    text("vtk-unstructured.vtk", "# vtk DataFile Version 3.0\ntest\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 0 float\n");
    const std::string vti = "<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\" version=\"0.1\" byte_order=\"LittleEndian\"%C>\n"
                            "<ImageData WholeExtent=\"0 3 0 2 0 4\" Origin=\"0 0 0\" Spacing=\"1 1 1\">\n<Piece Extent=\"0 3 0 2 0 4\">\n"
                            "<PointData Scalars=\"d\">\n<DataArray type=\"Float32\" Name=\"d\" format=\"ascii\">\n%D\n</DataArray>\n"
                            "</PointData>\n</Piece>\n</ImageData>\n</VTKFile>\n";
    auto vtiWith = [&](const std::string& compressor, const std::string& values) {
        std::string f = vti;
        f.replace(f.find("%C"), 2, compressor);
        f.replace(f.find("%D"), 2, values);
        return f;
    };
    std::string all, some;
    for (size_t i = 0; i < data.size(); ++i) all += std::to_string(int(data[i])) + " ";
    for (size_t i = 0; i < 10; ++i) some += std::to_string(int(data[i])) + std::string(20, ' ');
    text("good.vti", vtiWith("", all));
    text("vti-truncated.vti", vtiWith("", some));
    text("vti-lz4.vti", vtiWith(" compressor=\"vtkLZ4DataCompressor\"", all));
    text("vti-garbage.vti", "<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\"><ImageData WholeExtent=\"0 3 0 2\">");
    const std::string cube = "c1\nc2\n1 0 0 0\n4 0.5 0 0\n3 0 0.5 0\n5 0 0 0.5\n1 1.0 0 0 0\n";
    {
        std::string f = cube;
        for (int i = 0; i < NX * NY * NZ; ++i) f += std::to_string(i + 1) + (i % 6 == 5 ? "\n" : " ");
        text("good.cube", f);
        text("cube-truncated.cube", f.substr(0, f.size() / 2));
        std::string bad = f;
        bad.replace(bad.rfind("7 "), 2, "x7 ");
        text("cube-bad-number.cube", bad);
    }
    text("cube-bad-header.cube", "c1\nc2\n1 0 0\n");
    text("slc-volume.slc", "11111 64 64 32 8\n1.0 1.0 1.0\n");
    return 0;
}
