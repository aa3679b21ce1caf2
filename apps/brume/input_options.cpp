#include "input_options.h"
#include "brume/core/error.h"
#include "brume/core/parse.h"

#include <cmath>
#include <sstream>

namespace brume {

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

void addInputOptions(CLI::App& app, InputOptions& in, bool* given)
{
    const char* group = "Reading the input (any format brume convert reads; see docs/convert.md)";
    auto valued = [&](const char* name, const char* value, const char* help, std::function<void(const std::string&)> set) {
        app.add_option_function<std::string>(name, [set, given](const std::string& v) {
               set(v);
               if (given) *given = true;
           }, help)
            ->type_name(value)
            ->group(group);
    };
    auto flag = [&](const char* name, const char* help, std::function<void()> set) {
        app.add_flag_function(name, [set, given](int64_t) {
               set();
               if (given) *given = true;
           }, help)
            ->group(group);
    };
    valued("--from", "FORMAT", "vdb, nvdb, nifti, nrrd, mrc, dicom, metaimage, vtk, vti, cube, raw or mesh, where neither the extension nor the content says",
           [&in](const std::string& v) { in.from = v; });
    valued("--dims", "X,Y,Z", "raw: the array's size", [&in](const std::string& v) {
        auto d = numbers(v, 3, "--dims");
        for (int k = 0; k < 3; ++k) {
            if (!(d[size_t(k)] >= 1 && d[size_t(k)] <= 65536 && d[size_t(k)] == std::floor(d[size_t(k)])))
                throw UsageError("--dims must be whole numbers in [1, 65536]");
            in.dims[k] = int(d[size_t(k)]);
        }
    });
    valued("--type", "T", "raw: u8, i8, u16, i16, u32, i32, u64, i64, f32 or f64", [&in](const std::string& v) { in.type = v; });
    valued("--endian", "little|big", "raw: byte order (default little)", [&in](const std::string& v) {
        if (v != "little" && v != "big") throw UsageError("--endian must be little or big");
        in.bigEndian = v == "big";
    });
    valued("--header-bytes", "N", "raw: bytes to skip before the array (a header brume does not read)",
           [&in](const std::string& v) { in.headerBytes = (unsigned long long)parseInteger(v, "--header-bytes", 0, 1LL << 50); });
    valued("--spacing", "SX,SY,SZ", "raw: voxel size per axis (default --voxel-size)", [&in](const std::string& v) {
        auto d = numbers(v, 3, "--spacing");
        for (int k = 0; k < 3; ++k) {
            if (!(d[size_t(k)] > 0) || !std::isfinite(d[size_t(k)])) throw UsageError("--spacing must be three positive numbers, got '" + v + "'");
            in.spacing[k] = d[size_t(k)];
        }
    });
    valued("--origin", "X,Y,Z", "raw: the first voxel's centre (default 0,0,0)", [&in](const std::string& v) {
        auto d = numbers(v, 3, "--origin");
        for (int k = 0; k < 3; ++k) in.origin[k] = d[size_t(k)];
        in.hasOrigin = true;
    });
    valued("--series", "UID", "DICOM: the series to read where a folder holds several (info lists them)",
           [&in](const std::string& v) { in.series = v; });
    valued("--voxel-size", "S", "raw: voxel size (default 1); meshes: voxel size (default: diagonal / 256); point grids: the voxel size they are rasterised at (default: their own)",
           [&in](const std::string& v) { in.voxelSize = positive(v, "--voxel-size"); });
    valued("--half-width", "W", "meshes: narrow band half width in voxels (default 3)", [&in](const std::string& v) {
        in.halfWidth = parseNumber(v, "--half-width");
        if (!(in.halfWidth >= 1 && in.halfWidth <= 100)) throw UsageError("--half-width must be in [1, 100] voxels");
    });
    flag("--fog", "meshes: a fog volume (density 1 inside, a ramp across the band)", [&in] { in.fog = true; });
    flag("--no-volume-check", "meshes: accept a conversion that does not enclose the closed mesh's volume (by default it fails and, for convert, writes nothing)",
         [&in] { in.checkVolume = false; });
    valued("--point-radius", "R", "point grids without a 'pscale' attribute: each point a sphere of world radius R (default: each point goes into the voxel that holds it)",
           [&in](const std::string& v) { in.pointRadius = positive(v, "--point-radius"); });
    valued("--point-density", "D", "point grids without a 'density' attribute: each point's density (default 1)",
           [&in](const std::string& v) { in.pointDensity = positive(v, "--point-density"); });
    flag("--keep-nan", "dense volumes: keep NaN and infinite values (default: refuse the file)", [&in] { in.keepNaN = true; });
}

} // namespace brume
