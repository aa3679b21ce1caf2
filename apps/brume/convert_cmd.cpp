// brume convert IN OUT [options]: dense volumes and meshes in, sparse .vdb or .nvdb out.
#include "brume/convert/convert.h"
#include "brume/core/error.h"
#include "brume/core/parse.h"
#include "brume/volume/volume.h"
#include "commands.h"
#include "input_options.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <sys/stat.h>

namespace brume {

const char* kConvertHelp =
    "Usage: brume convert IN [IN...] OUT.vdb|OUT.nvdb [options] [operations]\n"
    "\n"
    "Inputs, by extension (or --from FORMAT):\n"
    "  .vdb                           OpenVDB grids: float; double, int32, int64, bool (read as float); point\n"
    "                                 grids (rasterised as density)\n"
    "  .nvdb                          NanoVDB float grids\n"
    "  .nii, .nii.gz, .hdr/.img       NIfTI-1 and NIfTI-2: data type, scl_slope/scl_inter, sform (else qform)\n"
    "  .nrrd, .nhdr                   NRRD, attached or detached, raw or gzip: space directions and origin\n"
    "  .mrc, .map, .ccp4              MRC/CCP4 maps: modes 0, 1, 2, 6, 12, cell size and angles, origin\n"
    "  a folder, .dcm                 DICOM: a series of slices (sorted by position) or a multi-frame file;\n"
    "                                 several IN are the files of one series\n"
    "  .mhd, .mha                     MetaImage: header with detached or attached data, raw or zlib\n"
    "  .vtk, .vti                     VTK image data: legacy STRUCTURED_POINTS, XML ImageData\n"
    "  .cube                          Gaussian cube (quantum chemistry), tilted axes, Bohr or Angstrom\n"
    "  .raw (with --dims and --type)  a raw array, x fastest, after --header-bytes\n"
    "  .obj, .ply, .off, .stl         triangle meshes: a narrow-band level set (or --fog, a fog volume)\n"
    "\n"
    "%INPUT%\n"
    "Options:\n"
    "  --grid NAME            the .vdb/.nvdb grid to convert (default: the first float grid)\n"
    "  --compression C        blosc, zip or none (default blosc), for .vdb and .nvdb\n"
    "  --half                 .vdb: store 16-bit floats\n"
    "  --name NAME            the output grid's name (default density; surface for level sets)\n"
    "  --quiet                no summary line\n"
    "\n"
    "Operations, applied in the order given:\n"
    "  --threshold T          voxels at or below T become inactive background: makes a dense scan sparse\n"
    "  --window LO,HI         remap active values to (v - LO) / (HI - LO), clamped to 0..1\n"
    "  --clip X0,Y0,Z0,X1,Y1,Z1  keep the voxels inside this world box\n"
    "  --resample S           resample (trilinear) to voxel size S, world axes\n"
    "  --prune                collapse constant regions into tiles\n"
    "  --set-background V     make V the background: the value outside the tree and of inactive voxels that\n"
    "                         held the old one (brume renders grids whose background is 0)\n"
    "  --stats                print what the grid holds at this point\n";

namespace {

std::vector<double> numbers(const std::string& s, size_t n, const std::string& what)
{
    std::vector<double> out;
    std::stringstream ss(s);
    std::string part;
    while (std::getline(ss, part, ',')) out.push_back(parseNumber(part, what));
    if (out.size() != n) throw UsageError("convert: " + what + " expects " + std::to_string(n) + " comma-separated numbers, got '" + s + "'");
    return out;
}

} // namespace

int convertCommand(const std::vector<std::string>& args)
{
    ConvertOptions o;
    std::vector<std::string> files;
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string& a = args[i];
        auto value = [&]() -> std::string {
            if (i + 1 >= args.size()) throw UsageError("convert: option " + a + " needs a value");
            return args[++i];
        };
        using K = ConvertOp::Kind;
        if (a == "-h" || a == "--help") {
            std::string help = kConvertHelp;
            help.replace(help.find("%INPUT%\n"), 8, kInputOptionsHelp);
            std::fputs(help.c_str(), stdout);
            return 0;
        }
        if (parseInputOption(args, i, o.input)) {
            --i;  // the loop steps past the option
            continue;
        }
        if (a == "--grid") o.grid = value();
        else if (a == "--compression") o.compression = value();
        else if (a == "--half") o.half = true;
        else if (a == "--name") o.name = value();
        else if (a == "--quiet" || a == "-q") o.quiet = true;
        else if (a == "--threshold") o.ops.push_back({K::Threshold, {parseNumber(value(), "--threshold")}});
        else if (a == "--window") {
            auto w = numbers(value(), 2, "--window");
            if (!(w[1] > w[0])) throw UsageError("convert: --window needs LO < HI");
            o.ops.push_back({K::Window, {w[0], w[1]}});
        } else if (a == "--clip") {
            auto c = numbers(value(), 6, "--clip");
            if (!(c[0] < c[3] && c[1] < c[4] && c[2] < c[5])) throw UsageError("convert: --clip needs X0 < X1, Y0 < Y1, Z0 < Z1");
            ConvertOp op{K::Clip, {}};
            for (int k = 0; k < 6; ++k) op.v[k] = c[size_t(k)];
            o.ops.push_back(op);
        } else if (a == "--resample") {
            double s = parseNumber(value(), "--resample");
            if (!(s > 0)) throw UsageError("convert: --resample must be a positive voxel size");
            o.ops.push_back({K::Resample, {s}});
        } else if (a == "--prune") o.ops.push_back({K::Prune, {}});
        else if (a == "--set-background") o.ops.push_back({K::SetBackground, {parseNumber(value(), "--set-background")}});
        else if (a == "--stats") o.ops.push_back({K::Stats, {}});
        else if (a.size() > 1 && a[0] == '-') throw UsageError("convert: unknown option '" + a + "' (try 'brume convert --help')");
        else files.push_back(a);
    }
    setLibraryWarnings(!o.quiet);
    if (files.size() < 2) throw UsageError("convert: expected IN and OUT (try 'brume convert --help')");
    const std::string in = files.front(), out = files.back();
    o.moreInputs.assign(files.begin() + 1, files.end() - 1);  // the further slices of a DICOM series
    {
        size_t slash = out.rfind('/');
        std::string dir = slash == std::string::npos ? "." : out.substr(0, slash);
        struct stat st{};
        if (stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) throw IoError(out + ": folder " + dir + " does not exist");
        if (stat(out.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) throw IoError(out + ": is a folder");
    }
    auto start = std::chrono::steady_clock::now();
    ConvertReport r = convertFile(in, out, o);
    double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    for (const std::string& n : r.notes) {
        if (n.rfind("stats: ", 0) == 0) std::printf("%s\n", n.c_str());
        else if (!o.quiet) std::fprintf(stderr, "brume: %s\n", n.c_str());
    }
    if (!o.quiet && r.volumeBound > 0)
        std::fprintf(stderr, "brume: the conversion encloses a volume of %.6g, the mesh %.6g (they may differ by %.3g at this voxel size)\n",
                     r.gridVolume, r.meshVolume, r.volumeBound);
    if (!o.quiet) {
        struct stat si{}, so{};
        stat(in.c_str(), &si);
        stat(out.c_str(), &so);
        std::fprintf(stderr, "brume: %s (%s, %.2f MB) -> %s (%.2f MB) in %.2f s: %zu active voxels, %zu leaves\n", in.c_str(),
                     r.inputFormat.c_str(), double(si.st_size) / 1e6, out.c_str(), double(so.st_size) / 1e6, secs, r.activeVoxels,
                     r.leaves);
    }
    return 0;
}

} // namespace brume
