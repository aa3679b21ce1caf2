// DICOM series (a folder, or several files) and single or multi-frame files through GDCM (Debian: libgdcm-dev), which reads every transfer
// syntax it has a codec for (JPEG baseline and lossless, JPEG-LS, JPEG 2000, RLE, deflate). brume groups
// the files by series, sorts the slices of one series by Image Position (Patient) along the slice normal
// (never by file name), places them in patient coordinates (DICOM's LPS, millimetres: +x to the patient's
// left, +y posterior, +z towards the head; then as RAS, brume's patient frame, dense.h), with voxel (i, j, k)'s centre at the first slice's position +
// i * row direction * column spacing + j * column direction * row spacing + k * the step between slices,
// which may be oblique (a tilted gantry shears the grid, exactly), and applies rescale slope and intercept
// (and an RT dose's Dose Grid Scaling).
#include "brume/core/error.h"
#include "dense.h"

#include <gdcmAttribute.h>
#include <gdcmDirectory.h>
#include <gdcmExplicitDataElement.h>
#include <gdcmImplicitDataElement.h>
#include <gdcmImageHelper.h>
#include <gdcmImageReader.h>
#include <gdcmScanner.h>
#include <gdcmTrace.h>
#include <gdcmUIDs.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace brume {
namespace {

const bool kLps[3] = {true, true, false};  // LPS -> RAS: x and y negated
const gdcm::Tag kSeries(0x0020, 0x000e), kModality(0x0008, 0x0060), kDescription(0x0008, 0x103e), kPosition(0x0020, 0x0032),
    kOrientation(0x0020, 0x0037), kFrames(0x0028, 0x0008), kRows(0x0028, 0x0010), kColumns(0x0028, 0x0011);

bool isFolder(const std::string& p)
{
    struct stat st{};
    return stat(p.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

std::vector<double> numbersOf(const char* s)
{
    std::vector<double> v;
    if (!s) return v;
    std::string t(s);
    std::replace(t.begin(), t.end(), '\\', ' ');
    std::istringstream in(t);
    double x;
    while (in >> x) v.push_back(x);
    return v;
}

std::string value(const gdcm::Scanner& s, const std::string& f, const gdcm::Tag& t)
{
    const char* v = s.GetValue(f.c_str(), t);
    std::string r = v ? v : "";
    while (!r.empty() && (r.back() == ' ' || r.back() == '\0')) r.pop_back();
    return r;
}

// GDCM's JPEG codecs (libjpeg) print their own messages to stderr while they try 8-bit then 12-bit
// decoding, even when the image decodes; brume reports failures itself. Files are read before rendering
// starts, on one thread.
class QuietStderr {
public:
    QuietStderr()
    {
        std::fflush(stderr);
        mSaved = dup(STDERR_FILENO);
        int null = open("/dev/null", O_WRONLY);
        if (mSaved >= 0 && null >= 0) dup2(null, STDERR_FILENO);
        if (null >= 0) close(null);
    }
    ~QuietStderr()
    {
        std::fflush(stderr);
        if (mSaved >= 0) {
            dup2(mSaved, STDERR_FILENO);
            close(mSaved);
        }
    }

private:
    int mSaved = -1;
};

struct Slice {
    std::string file;
    glm::dvec3 position;
    double along;  // position along the slice normal
};

// One file's pixels as floats, rescaled; `expect` the voxels it must hold.
std::vector<float> pixels(const std::string& file, size_t expect, std::vector<double>* originOut = nullptr,
                          std::vector<double>* spacingOut = nullptr, std::vector<double>* cosinesOut = nullptr, unsigned* dims = nullptr,
                          std::vector<double>* frameOffsets = nullptr)
{
    gdcm::ImageReader reader;
    reader.SetFileName(file.c_str());
    bool read;
    {
        QuietStderr quiet;  // the JPEG codecs speak while GDCM reads the image's header too
        read = reader.Read();
    }
    if (!read) throw IoError(file + ": cannot read as a DICOM image (not DICOM, no pixel data, or corrupt)");
    const gdcm::Image& img = reader.GetImage();
    const gdcm::PixelFormat& pf = img.GetPixelFormat();
    if (pf.GetSamplesPerPixel() != 1)
        throw IoError(file + ": a colour DICOM image (" + std::to_string(pf.GetSamplesPerPixel()) + " samples per pixel); brume reads one");
    unsigned d[3] = {img.GetDimension(0), img.GetDimension(1), img.GetNumberOfDimensions() > 2 ? img.GetDimension(2) : 1u};
    if (dims) std::copy(d, d + 3, dims);
    const size_t count = size_t(d[0]) * d[1] * d[2];
    if (expect && count != expect)
        throw IoError(file + ": " + std::to_string(d[0]) + " x " + std::to_string(d[1]) + " pixels, unlike the series' other slices");
    const gdcm::TransferSyntax& ts = img.GetTransferSyntax();
    struct stat st{};
    stat(file.c_str(), &st);
    const double declared = double(img.GetBufferLength());
    // The file holds its pixels (uncompressed), or a codec's stream that could inflate to them.
    checkDeclared(file, declared, ts.IsEncapsulated() ? 1100.0 * double(st.st_size) : double(st.st_size), "pixel data");
    const gdcm::File& f = reader.GetFile();
    const gdcm::DataSet& ds = f.GetDataSet();
    {
        // GDCM reads a file cut short with zeros for what is missing ("Incomplete Pixel Data"): the
        // dataset it holds is then longer than the file.
        // A file without the 128-byte preamble and "DICM" (raw implicit little endian, as older archives
        // hold) has none of the 132 bytes GetFullLength counts for them.
        const bool implicit = f.GetHeader().GetDataSetTransferSyntax().IsImplicit();
        const uint64_t header = uint64_t(f.GetHeader().GetFullLength()) - (f.GetHeader().GetPreamble().IsEmpty() ? 132u : 0u);
        const uint64_t length = uint64_t(implicit ? ds.GetLength<gdcm::ImplicitDataElement>() : ds.GetLength<gdcm::ExplicitDataElement>()) + header;
        if (length > uint64_t(st.st_size))
            throw IoError(file + ": truncated: its elements need " + std::to_string(length) + " bytes, the file has " +
                          std::to_string(uint64_t(st.st_size)));
    }
    std::vector<char> buf(size_t(img.GetBufferLength()));
    bool decoded;
    {
        QuietStderr quiet;
        decoded = img.GetBuffer(buf.data());
    }
    if (!decoded) {
        gdcm::UIDs uid;
        const char* name = uid.SetFromUID(ts.GetString()) ? uid.GetName() : nullptr;
        throw IoError(file + ": its transfer syntax, " + std::string(name ? name : "unknown") + " (" + ts.GetString() +
                      "), cannot be decoded here");
    }
    Scalar type;
    switch (pf.GetScalarType()) {
    case gdcm::PixelFormat::UINT8: type = Scalar::U8; break;
    case gdcm::PixelFormat::INT8: type = Scalar::I8; break;
    case gdcm::PixelFormat::UINT12: case gdcm::PixelFormat::UINT16: type = Scalar::U16; break;
    case gdcm::PixelFormat::INT12: case gdcm::PixelFormat::INT16: type = Scalar::I16; break;
    case gdcm::PixelFormat::UINT32: type = Scalar::U32; break;
    case gdcm::PixelFormat::INT32: type = Scalar::I32; break;
    case gdcm::PixelFormat::FLOAT32: type = Scalar::F32; break;
    case gdcm::PixelFormat::FLOAT64: type = Scalar::F64; break;
    default:
        throw IoError(file + ": DICOM pixels of " + std::to_string(pf.GetBitsAllocated()) + " bit" + (pf.GetBitsAllocated() == 1 ? " (a segmentation?)" : "s") +
                      " are not read");
    }
    if (buf.size() < count * scalarBytes(type)) throw IoError(file + ": the pixel data is shorter than its dimensions need (truncated?)");
    // Frames in time (a cine: the Frame Increment Pointer names Frame Time or Frame Time Vector) are not a
    // volume; GDCM would take the frame time as the slice step.
    if (d[2] > 1 && ds.FindDataElement(gdcm::Tag(0x0028, 0x0009))) {
        gdcm::Attribute<0x0028, 0x0009> fip;
        fip.SetFromDataElement(ds.GetDataElement(gdcm::Tag(0x0028, 0x0009)));
        for (unsigned i = 0; i < fip.GetNumberOfValues(); ++i)
            if (fip.GetValue(i) == gdcm::Tag(0x0018, 0x1063) || fip.GetValue(i) == gdcm::Tag(0x0018, 0x1065))
                throw IoError(file + ": a time series (" + std::to_string(d[2]) + " frames in time: its Frame Increment Pointer is Frame "
                              "Time), not a 3-D volume; brume reads volumes");
    }
    std::vector<float> out(count);
    decodeScalars(reinterpret_cast<const unsigned char*>(buf.data()), count, type, __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__, out.data());
    std::vector<double> rescale = gdcm::ImageHelper::GetRescaleInterceptSlopeValue(f);  // {intercept, slope}
    double intercept = rescale.size() == 2 ? rescale[0] : 0.0, slope = rescale.size() == 2 ? rescale[1] : 1.0;
    if (ds.FindDataElement(gdcm::Tag(0x3004, 0x000e))) {  // RT dose: Dose Grid Scaling, in Gy per stored value
        gdcm::Attribute<0x3004, 0x000e> scaling;
        scaling.SetFromDataElement(ds.GetDataElement(gdcm::Tag(0x3004, 0x000e)));
        slope = scaling.GetValue();
        intercept = 0.0;
    }
    if (slope != 1.0 || intercept != 0.0)
        for (float& v : out) v = float(double(v) * slope + intercept);
    if (originOut) *originOut = gdcm::ImageHelper::GetOriginValue(f);
    if (spacingOut) *spacingOut = gdcm::ImageHelper::GetSpacingValue(f);
    if (cosinesOut) *cosinesOut = gdcm::ImageHelper::GetDirectionCosinesValue(f);
    if (frameOffsets && ds.FindDataElement(gdcm::Tag(0x3004, 0x000c))) {
        gdcm::Attribute<0x3004, 0x000c> offsets;
        offsets.SetFromDataElement(ds.GetDataElement(gdcm::Tag(0x3004, 0x000c)));
        frameOffsets->assign(offsets.GetValues(), offsets.GetValues() + offsets.GetNumberOfValues());
    }
    return out;
}

} // namespace

namespace {

struct Scan {
    gdcm::Scanner scan;
    std::map<std::string, std::vector<std::string>> bySeries;  // series UID -> its files, sorted
    std::string named;                                         // the one file given, if so
    std::string describe(const std::string& uid)
    {
        const std::string& f = bySeries[uid].front();
        std::string d = value(scan, f, kDescription);
        return uid + " (" + value(scan, f, kModality) + (d.empty() ? "" : ", " + d) + ", " + std::to_string(bySeries[uid].size()) +
               " file" + (bySeries[uid].size() == 1 ? "" : "s") + ")";
    }
};

// The DICOM files among a folder's (and its subfolders'), one file, or several files, by series.
void scanFiles(const std::vector<std::string>& paths, Scan& s)
{
    gdcm::Trace::SetWarning(false);  // GDCM prints its own warnings otherwise
    gdcm::Trace::SetError(false);
    const std::string& first = paths.at(0);
    std::vector<std::string> files;
    if (paths.size() == 1 && isFolder(first)) {
        gdcm::Directory d;
        d.Load(first, /*recursive=*/true);
        files = d.GetFilenames();
    } else if (paths.size() == 1) {
        // One file: that file alone (multi-frame, or one slice); its folder reads the whole series.
        struct stat st{};
        if (stat(first.c_str(), &st) != 0) throw IoError(first + ": no such file");
        s.named = first;
        files = {first};
    } else {
        files = paths;
    }
    std::sort(files.begin(), files.end());
    for (const gdcm::Tag& t : {kSeries, kModality, kDescription, kPosition, kOrientation, kFrames, kRows, kColumns}) s.scan.AddTag(t);
    if (!s.scan.Scan(files)) throw IoError(first + ": cannot scan for DICOM files");
    for (const std::string& f : files)
        if (s.scan.IsKey(f.c_str())) s.bySeries[value(s.scan, f, kSeries)].push_back(f);
    if (s.bySeries.empty()) throw IoError(first + (s.named.empty() ? ": holds no DICOM image files" : ": not a DICOM file GDCM can read"));
}

} // namespace

std::vector<std::string> listDicomSeries(const std::vector<std::string>& paths)
{
    Scan s;
    scanFiles(paths, s);
    std::vector<std::string> out;
    for (const auto& [uid, files] : s.bySeries) out.push_back(s.describe(uid));
    return out;
}

DenseGrid readDicom(const std::vector<std::string>& paths, const std::string& series)
{
    const std::string& first = paths.at(0);
    Scan sc;
    scanFiles(paths, sc);
    gdcm::Scanner& scan = sc.scan;
    auto& bySeries = sc.bySeries;
    const std::string& named = sc.named;
    auto describe = [&](const std::string& uid) { return sc.describe(uid); };
    std::string uid = series;
    if (uid.empty() && !named.empty()) uid = value(scan, named, kSeries);
    if (uid.empty()) {
        if (bySeries.size() > 1) {
            std::string list;
            for (const auto& [u, fs] : bySeries) list += (list.empty() ? "" : "; ") + describe(u);
            throw IoError(first + ": holds " + std::to_string(bySeries.size()) + " series: " + list + "; pick one with --series UID");
        }
        uid = bySeries.begin()->first;
    }
    if (!bySeries.count(uid)) throw IoError(first + ": no series " + uid + " among its DICOM files");
    std::vector<std::string> chosen = bySeries[uid];
    DenseGrid g;
    g.about.push_back("  series " + describe(uid));
    for (const auto& [u, fs] : bySeries)
        if (u != uid) g.about.push_back("  also series " + describe(u) + " (--series UID reads it)");
    if (chosen.size() == 1) {
        // One file: multi-frame (enhanced CT/MR, RT dose) or a single slice.
        std::vector<double> origin, spacing, cos, offsets;
        unsigned dims[3];
        g.values = pixels(chosen.front(), 0, &origin, &spacing, &cos, dims, &offsets);
        for (int k = 0; k < 3; ++k) g.n[k] = dims[k];
        if (origin.size() != 3 || spacing.size() < 2 || cos.size() != 6) throw IoError(chosen.front() + ": no image position, spacing or orientation");
        if (!scan.GetValue(chosen.front().c_str(), kPosition) && !scan.GetValue(chosen.front().c_str(), kOrientation))
            g.notes.push_back("note: " + chosen.front() + ": no Image Position or Orientation (Patient): placed as GDCM defaults them "
                              "(the first voxel at the origin, rows along x, columns along y)");
        glm::dvec3 row(cos[0], cos[1], cos[2]), col(cos[3], cos[4], cos[5]), normal = glm::cross(row, col);
        double dz = spacing.size() > 2 ? spacing[2] : 1.0;
        if (offsets.size() == size_t(dims[2]) && dims[2] > 1) {
            // RT dose (PS3.3 C.8.8.3.2): Image Position is the first frame's; the offsets are relative to it
            // (the first 0) or, in an axial grid, each frame's patient z (the first equal to Image Position's
            // z). Either way frame k lies offset k - offset 0 along the normal from Image Position, the sign
            // the direction along row x column; evenly spaced.
            dz = (offsets.back() - offsets.front()) / double(dims[2] - 1);
            for (size_t k = 1; k < offsets.size(); ++k)
                if (std::abs(offsets[k] - offsets[0] - dz * double(k)) > 1e-3 * std::abs(dz) + 1e-6)
                    throw IoError(chosen.front() + ": its frames are not evenly spaced (Grid Frame Offset Vector); brume reads regular grids");
            if (std::abs(offsets[0]) > 1e-6 && std::abs(offsets[0] - origin[2]) > 1e-6)
                g.notes.push_back("note: " + chosen.front() + ": its Grid Frame Offset Vector starts at " + std::to_string(offsets[0]) +
                                  ", neither 0 (relative) nor Image Position's z (absolute): the frames are placed from Image Position, "
                                  "the first frame's");
        }
        g.worldFromIndex[0] = glm::dvec4(row * spacing[0], 0.0);
        g.worldFromIndex[1] = glm::dvec4(col * spacing[1], 0.0);
        g.worldFromIndex[2] = glm::dvec4(normal * dz, 0.0);
        g.worldFromIndex[3] = glm::dvec4(origin[0], origin[1], origin[2], 1.0);
        toRas(g, kLps, "DICOM LPS (millimetres)");
        countNonFinite(g);
        return g;
    }
    // A series of slices: one orientation, sorted along its normal, evenly spaced.
    std::vector<double> iop = numbersOf(scan.GetValue(chosen.front().c_str(), kOrientation));
    if (iop.size() != 6) throw IoError(chosen.front() + ": no Image Orientation (Patient)");
    glm::dvec3 row(iop[0], iop[1], iop[2]), col(iop[3], iop[4], iop[5]), normal = glm::normalize(glm::cross(row, col));
    std::vector<Slice> slices;
    for (const std::string& f : chosen) {
        std::vector<double> o = numbersOf(scan.GetValue(f.c_str(), kOrientation)), p = numbersOf(scan.GetValue(f.c_str(), kPosition));
        if (o.size() != 6 || p.size() != 3) throw IoError(f + ": no Image Position or Orientation (Patient)");
        for (int k = 0; k < 6; ++k)
            if (std::abs(o[size_t(k)] - iop[size_t(k)]) > 1e-4) throw IoError(f + ": its orientation differs from the series' first slice's");
        if (std::atoi(value(scan, f, kFrames).c_str()) > 1) throw IoError(f + ": a multi-frame file inside a series of slices");
        glm::dvec3 pos(p[0], p[1], p[2]);
        slices.push_back({f, pos, glm::dot(pos, normal)});
    }
    std::sort(slices.begin(), slices.end(), [](const Slice& a, const Slice& b) { return a.along < b.along; });
    const size_t n = slices.size();
    glm::dvec3 step = (slices.back().position - slices.front().position) / double(n - 1);
    const double dz = glm::length(step);
    if (!(dz > 0)) throw IoError(first + ": its slices all lie at one position");
    // Every slice where the step puts it, within 1% of the spacing (rounding in the files' decimal
    // positions); further off is a gap, a missing slice or uneven spacing, which no regular grid holds.
    double worst = 0;
    for (size_t k = 0; k < n; ++k) {
        double off = glm::length(slices[k].position - (slices.front().position + double(k) * step));
        worst = std::max(worst, off);
        if (k > 0 && glm::length(slices[k].position - slices[k - 1].position) < 1e-6 * dz)
            throw IoError(slices[k].file + ": lies at the same position as " + slices[k - 1].file);
    }
    if (worst > 0.01 * dz) {
        char b[512];
        std::snprintf(b, sizeof b, "%s: the series' %zu slices are not evenly spaced (a slice lies %.3g mm from where a %.4g mm step puts it: a gap, "
                      "a missing slice or varying spacing); brume reads regular grids", first.c_str(), n, worst, dz);
        throw IoError(b);
    }
    if (std::abs(glm::dot(step / dz, normal)) < 1.0 - 1e-6) {
        char b[256];
        std::snprintf(b, sizeof b, "note: %s: the slices step %.3g degrees off their normal (a tilted gantry): the grid is sheared to place "
                      "each slice where it lies", first.c_str(), std::acos(std::min(1.0, std::abs(glm::dot(step / dz, normal)))) * 180.0 / M_PI);
        g.notes.push_back(b);
    }
    std::vector<double> spacing;
    unsigned dims[3];
    std::vector<float> firstSlice = pixels(slices.front().file, 0, nullptr, &spacing, nullptr, dims);
    if (spacing.size() < 2) throw IoError(slices.front().file + ": no pixel spacing");
    g.n[0] = dims[0];
    g.n[1] = dims[1];
    g.n[2] = int64_t(n);
    const size_t per = size_t(dims[0]) * dims[1];
    g.values.resize(per * n);
    std::copy(firstSlice.begin(), firstSlice.end(), g.values.begin());
    for (size_t k = 1; k < n; ++k) {
        std::vector<float> s = pixels(slices[k].file, per);
        std::copy(s.begin(), s.end(), g.values.begin() + std::ptrdiff_t(k * per));
    }
    g.worldFromIndex[0] = glm::dvec4(row * spacing[0], 0.0);
    g.worldFromIndex[1] = glm::dvec4(col * spacing[1], 0.0);
    g.worldFromIndex[2] = glm::dvec4(step, 0.0);
    g.worldFromIndex[3] = glm::dvec4(slices.front().position, 1.0);
    toRas(g, kLps, "DICOM LPS (millimetres)");
    countNonFinite(g);
    return g;
}

} // namespace brume
