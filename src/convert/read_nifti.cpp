// NIfTI-1 and NIfTI-2 through nifticlib (Debian: libnifti2-dev), which handles both versions, .nii.gz
// and header/image pairs, and computes the qform matrix from the quaternion.
#include "brume/core/error.h"
#include "dense.h"

#include <nifti/nifti2_io.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <sys/stat.h>
#include <unistd.h>

namespace brume {
namespace {

template <class T> void copyAs(const void* src, size_t n, std::vector<float>& out)
{
    const T* p = static_cast<const T*>(src);
    for (size_t i = 0; i < n; ++i) out[i] = float(p[i]);
}

bool endsWith(const std::string& s, const char* t)
{
    size_t n = std::strlen(t);
    return s.size() >= n && s.compare(s.size() - n, n, t) == 0;
}

// nifticlib finds a file's parts by its extension; a single-file NIfTI under another name (read with
// --from nifti) is read through a link named .nii (or .nii.gz), removed afterwards.
struct NiftiName {
    std::string name, dir;
    explicit NiftiName(const std::string& path) : name(path)
    {
        if (endsWith(path, ".nii") || endsWith(path, ".nii.gz") || endsWith(path, ".hdr") || endsWith(path, ".img") ||
            endsWith(path, ".hdr.gz") || endsWith(path, ".img.gz"))
            return;
        const char* tmp = std::getenv("TMPDIR");
        std::string t = std::string(tmp && *tmp ? tmp : "/tmp") + "/brume-nifti-XXXXXX";
        char* real = realpath(path.c_str(), nullptr);
        if (!real || !mkdtemp(t.data())) {
            std::free(real);
            return;
        }
        dir = t;
        unsigned char magic[2] = {};
        if (FILE* f = std::fopen(path.c_str(), "rb")) {
            (void)!std::fread(magic, 1, 2, f);
            std::fclose(f);
        }
        name = dir + (magic[0] == 0x1f && magic[1] == 0x8b ? "/volume.nii.gz" : "/volume.nii");
        if (symlink(real, name.c_str()) != 0) name = path;
        std::free(real);
    }
    ~NiftiName()
    {
        if (dir.empty()) return;
        std::remove(name.c_str());
        rmdir(dir.c_str());
    }
};

} // namespace

DenseGrid readNifti(const std::string& path)
{
    struct stat st{};
    if (stat(path.c_str(), &st) != 0) throw IoError(path + ": no such file");
    NiftiName link(path);
    const char* name = link.name.c_str();
    nifti_set_debug_level(0);  // nifticlib prints its own messages otherwise
    // Header first: its sizes are checked against the file before the data is read.
    std::unique_ptr<nifti_image, void (*)(nifti_image*)> hdr(nifti_image_read(name, 0), nifti_image_free);
    if (!hdr) throw IoError(path + ": not a readable NIfTI-1 or NIfTI-2 file (bad or truncated header)");
    nifti_image& h = *hdr;
    if (h.nt > 1 || h.nu > 1 || h.nv > 1 || h.nw > 1)
        throw IoError(path + ": holds " + std::to_string(h.ndim) + "-D data (" + std::to_string(h.nt) +
                      " volumes); brume converts one 3-D volume");
    if (h.nx < 1 || h.ny < 1 || h.nz < 1 || h.nx > (1 << 16) || h.ny > (1 << 16) || h.nz > (1 << 16))
        throw IoError(path + ": dimensions " + std::to_string(h.nx) + " x " + std::to_string(h.ny) + " x " +
                      std::to_string(h.nz) + " are out of range");
    switch (h.datatype) {
    case DT_UINT8: case DT_INT8: case DT_INT16: case DT_UINT16: case DT_INT32: case DT_UINT32:
    case DT_FLOAT32: case DT_FLOAT64: case DT_INT64: case DT_UINT64: break;
    default:
        throw IoError(path + ": NIfTI data type " + std::to_string(h.datatype) + " (" + nifti_datatype_string(h.datatype) +
                      ") is not a scalar brume converts");
    }
    // nifticlib allocates what the header declares before reading: refuse a header that declares more
    // than its image file could hold (deflate inflates at most about 1032:1).
    {
        struct stat ds{};
        double have = h.iname && stat(h.iname, &ds) == 0 ? double(ds.st_size) : 0.0;
        bool gz = h.iname && nifti_is_gzfile(h.iname);
        double declared = double(h.nvox) * double(h.nbyper), most = gz ? 1100.0 * have : have - double(h.iname_offset);
        if (declared > most)
            throw IoError(path + ": the header declares " + std::to_string(size_t(declared)) + " bytes of voxel data, more than " +
                          (h.iname && link.dir.empty() ? std::string(h.iname) : path) + " can hold (truncated?)");
    }
    std::unique_ptr<nifti_image, void (*)(nifti_image*)> img(nifti_image_read(name, 1), nifti_image_free);
    if (!img || !img->data) throw IoError(path + ": the voxel data is missing or shorter than the header says (truncated?)");
    DenseGrid g;
    g.n[0] = img->nx;
    g.n[1] = img->ny;
    g.n[2] = img->nz;
    size_t n = size_t(img->nx * img->ny * img->nz);
    g.values.resize(n);
    switch (img->datatype) {
    case DT_UINT8: copyAs<uint8_t>(img->data, n, g.values); break;
    case DT_INT8: copyAs<int8_t>(img->data, n, g.values); break;
    case DT_INT16: copyAs<int16_t>(img->data, n, g.values); break;
    case DT_UINT16: copyAs<uint16_t>(img->data, n, g.values); break;
    case DT_INT32: copyAs<int32_t>(img->data, n, g.values); break;
    case DT_UINT32: copyAs<uint32_t>(img->data, n, g.values); break;
    case DT_INT64: copyAs<int64_t>(img->data, n, g.values); break;
    case DT_UINT64: copyAs<uint64_t>(img->data, n, g.values); break;
    case DT_FLOAT32: copyAs<float>(img->data, n, g.values); break;
    case DT_FLOAT64: copyAs<double>(img->data, n, g.values); break;
    }
    // nifticlib replaces NaN and infinite floats by 0 as it reads, silently; brume must see them (to
    // refuse the file, or keep them with --keep-nan), so float data is read again from the file as stored.
    if (img->datatype == DT_FLOAT32 || img->datatype == DT_FLOAT64) {
        znzFile f = znzopen(img->iname, "rb", nifti_is_gzfile(img->iname));
        if (znz_isnull(f)) throw IoError(path + ": cannot reopen " + img->iname);
        std::vector<unsigned char> raw(n * size_t(img->nbyper));
        // znzseek returns fseek's 0 for a plain file but gzseek's new offset for a gzipped one: -1 is its failure.
        bool ok = znzseek(f, znz_off_t(img->iname_offset), SEEK_SET) >= 0 && znzread(raw.data(), 1, raw.size(), f) == raw.size();
        znzclose(f);
        if (!ok) throw IoError(path + ": the voxel data is shorter than the header says (truncated?)");
        if (img->byteorder != nifti_short_order()) {
            if (img->nbyper == 4) nifti_swap_4bytes(int64_t(n), raw.data());
            else nifti_swap_8bytes(int64_t(n), raw.data());
        }
        if (img->datatype == DT_FLOAT32) copyAs<float>(raw.data(), n, g.values);
        else copyAs<double>(raw.data(), n, g.values);
    }
    // scl_slope 0 means "no scaling" (NIfTI-1 section on scl_slope).
    if (img->scl_slope != 0.0 && std::isfinite(img->scl_slope) && (img->scl_slope != 1.0 || img->scl_inter != 0.0))
        for (float& v : g.values) v = float(double(v) * img->scl_slope + img->scl_inter);
    // Placement: the sform where sform_code > 0, else the qform where qform_code > 0, else pixdim scaling
    // (the three methods of nifti1.h).
    const nifti_dmat44* m = img->sform_code > 0 ? &img->sto_xyz : img->qform_code > 0 ? &img->qto_xyz : nullptr;
    if (m) {
        for (int c = 0; c < 4; ++c)
            for (int r = 0; r < 4; ++r) g.worldFromIndex[c][r] = m->m[r][c];
    } else {
        for (int k = 0; k < 3; ++k) g.worldFromIndex[k][k] = img->pixdim[k + 1] > 0 ? img->pixdim[k + 1] : 1.0;
    }
    countNonFinite(g);
    return g;
}

void toRas(DenseGrid& g, const bool flip[3], const std::string& frame)
{
    for (int r = 0; r < 3; ++r)
        if (flip[r])
            for (int c = 0; c < 4; ++c) g.worldFromIndex[c][r] = 0.0 - g.worldFromIndex[c][r];  // 0 stays +0
    g.about.push_back("  patient coordinates: the file's " + frame + ", as RAS (+x the patient's right, +y anterior, +z towards the head)");
}

void countNonFinite(DenseGrid& g)
{
    for (float v : g.values) {
        if (std::isnan(v)) ++g.nan;
        else if (std::isinf(v)) ++g.infinite;
    }
}

} // namespace brume
