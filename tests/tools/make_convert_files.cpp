// make_convert_files OUTDIR: good and bad inputs for `brume convert`, one file per case, for
// tests/convert_bad.sh. Good files are made from the formats' specifications (tests/convert/test_files.h);
// each bad one breaks one thing.
#include "../convert/test_files.h"

#include <cmath>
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
    return 0;
}
