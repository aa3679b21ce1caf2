#include "input_options.h"
#include "brume/core/error.h"
#include "brume/core/parse.h"

#include <cmath>
#include <sstream>

namespace brume {

const char* kInputOptionsHelp =
    "Reading the input (any format brume convert reads; see docs/convert.md):\n"
    "  --from FORMAT            vdb, nvdb, nifti, nrrd, mrc, dicom, metaimage, vtk, vti, cube, raw or mesh,\n"
    "                           where neither the extension nor the content says\n"
    "  --dims X,Y,Z             raw: the array's size\n"
    "  --type T                 raw: u8, i8, u16, i16, u32, i32, u64, i64, f32 or f64\n"
    "  --endian little|big      raw: byte order (default little)\n"
    "  --header-bytes N         raw: bytes to skip before the array (a header brume does not read)\n"
    "  --spacing SX,SY,SZ       raw: voxel size per axis (default --voxel-size)\n"
    "  --origin X,Y,Z           raw: the first voxel's centre (default 0,0,0)\n"
    "  --series UID             DICOM: the series to read where a folder holds several (info lists them)\n"
    "  --voxel-size S           raw: voxel size (default 1); meshes: voxel size (default: diagonal / 256);\n"
    "                           point grids: the voxel size they are rasterised at (default: their own)\n"
    "  --half-width W           meshes: narrow band half width in voxels (default 3)\n"
    "  --fog                    meshes: a fog volume (density 1 inside, a ramp across the band)\n"
    "  --no-volume-check        meshes: accept a conversion that does not enclose the closed mesh's volume\n"
    "                           (by default it fails and, for convert, writes nothing)\n"
    "  --point-radius R         point grids without a 'pscale' attribute: each point a sphere of world radius R\n"
    "                           (default: each point goes into the voxel that holds it)\n"
    "  --point-density D        point grids without a 'density' attribute: each point's density (default 1)\n"
    "  --keep-nan               dense volumes: keep NaN and infinite values (default: refuse the file)\n";

namespace {

std::vector<double> numbers(const std::string& s, size_t n, const std::string& what)
{
    std::vector<double> out;
    std::stringstream ss(s);
    std::string part;
    while (std::getline(ss, part, ',')) out.push_back(parseNumber(part, what));
    if (out.size() != n) throw UsageError(what + " expects " + std::to_string(n) + " comma-separated numbers, got '" + s + "'");
    return out;
}

double positive(const std::string& v, const std::string& what)
{
    double x = parseNumber(v, what);
    if (!(x > 0) || !std::isfinite(x)) throw UsageError(what + " must be a positive number, got '" + v + "'");
    return x;
}

} // namespace

bool parseInputOption(const std::vector<std::string>& args, size_t& i, InputOptions& in)
{
    const std::string& a = args[i];
    const size_t eq = a.find('=');
    const std::string name = a.rfind("--", 0) == 0 && eq != std::string::npos ? a.substr(0, eq) : a;
    static const char* flags[] = {"--fog", "--no-volume-check", "--keep-nan"};
    static const char* valued[] = {"--from", "--dims", "--type", "--endian", "--voxel-size", "--half-width", "--point-radius",
                                   "--point-density", "--header-bytes", "--spacing", "--origin", "--series"};
    bool isFlag = false, isValued = false;
    for (const char* f : flags) isFlag = isFlag || name == f;
    for (const char* v : valued) isValued = isValued || name == v;
    if (!isFlag && !isValued) return false;
    if (isFlag) {
        if (name != a) throw UsageError(name + " takes no value");
        if (name == "--fog") in.fog = true;
        else if (name == "--no-volume-check") in.checkVolume = false;
        else in.keepNaN = true;
        ++i;
        return true;
    }
    std::string value;
    if (name != a) value = a.substr(eq + 1);
    else if (i + 1 < args.size()) value = args[++i];
    else throw UsageError("option " + name + " needs a value");
    ++i;
    if (name == "--from") in.from = value;
    else if (name == "--dims") {
        auto d = numbers(value, 3, "--dims");
        for (int k = 0; k < 3; ++k) {
            if (!(d[size_t(k)] >= 1 && d[size_t(k)] <= 65536 && d[size_t(k)] == std::floor(d[size_t(k)])))
                throw UsageError("--dims must be whole numbers in [1, 65536]");
            in.dims[k] = int(d[size_t(k)]);
        }
    } else if (name == "--type") in.type = value;
    else if (name == "--endian") {
        if (value != "little" && value != "big") throw UsageError("--endian must be little or big");
        in.bigEndian = value == "big";
    } else if (name == "--voxel-size") in.voxelSize = positive(value, "--voxel-size");
    else if (name == "--half-width") {
        in.halfWidth = parseNumber(value, "--half-width");
        if (!(in.halfWidth >= 1 && in.halfWidth <= 100)) throw UsageError("--half-width must be in [1, 100] voxels");
    } else if (name == "--point-radius") in.pointRadius = positive(value, "--point-radius");
    else if (name == "--header-bytes") in.headerBytes = (unsigned long long)parseInteger(value, "--header-bytes", 0, 1LL << 50);
    else if (name == "--spacing") {
        auto v = numbers(value, 3, "--spacing");
        for (int k = 0; k < 3; ++k) {
            if (!(v[size_t(k)] > 0) || !std::isfinite(v[size_t(k)])) throw UsageError("--spacing must be three positive numbers, got '" + value + "'");
            in.spacing[k] = v[size_t(k)];
        }
    } else if (name == "--origin") {
        auto v = numbers(value, 3, "--origin");
        for (int k = 0; k < 3; ++k) in.origin[k] = v[size_t(k)];
        in.hasOrigin = true;
    } else if (name == "--series") in.series = value;
    else in.pointDensity = positive(value, "--point-density");
    return true;
}

} // namespace brume
