// brume convert IN OUT [options]: dense volumes and meshes in, sparse .vdb or .nvdb out.
#include "brume/convert/convert.h"
#include "brume/core/error.h"
#include "brume/core/parse.h"
#include "brume/volume/volume.h"
#include "commands.h"
#include "input_options.h"
#include "cli.h"

#include <functional>
#include <map>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <sys/stat.h>

namespace brume {

namespace {

const char* kConvertAbout =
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
    "\n";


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
    CLI::App app(kConvertAbout, "brume convert");
    setUpCommand(app);
    app.add_option("IN... OUT", files, "the input (several: the files of one DICOM series) and the .vdb or .nvdb to write")
        ->required()
        ->type_name("");
    addInputOptions(app, o.input);
    const char* options = "Options";
    app.add_option("--grid", o.grid, "the .vdb/.nvdb grid to convert, by name or #I as brume info numbers them (default: the first float grid)")->type_name("NAME|#I")->group(options);
    app.add_option("--compression", o.compression, "blosc, zip or none, for .vdb and .nvdb")
        ->type_name("C")
        ->default_str("blosc")
        ->group(options);
    app.add_flag("--half", o.half, ".vdb: store 16-bit floats")->group(options);
    app.add_option("--name", o.name, "the output grid's name (default density; surface for level sets)")->type_name("NAME")->group(options);
    app.add_flag("-q,--quiet", o.quiet, "no summary line")->group(options);
    // Operations run in the order given: each is read back from CLI11's parse order.
    const char* ops = "Operations, applied in the order given";
    using K = ConvertOp::Kind;
    struct OpOption {
        CLI::Option* option;
        std::function<ConvertOp(const std::string&)> make;
    };
    std::vector<OpOption> opOptions;
    auto op = [&](const char* name, const char* value, const char* help, std::function<ConvertOp(const std::string&)> make) {
        CLI::Option* added = *value ? app.add_option(name)->type_name(value)->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
                                    : app.add_flag(name)->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
        added->description(help)->group(ops);
        opOptions.push_back({added, std::move(make)});
    };
    op("--threshold", "T", "voxels at or below T become inactive background: makes a dense scan sparse",
       [](const std::string& v) { return ConvertOp{K::Threshold, {parseNumber(v, "--threshold")}}; });
    op("--window", "LO,HI", "remap active values to (v - LO) / (HI - LO), clamped to 0..1", [](const std::string& v) {
        auto w = numbers(v, 2, "--window");
        if (!(w[1] > w[0])) throw UsageError("convert: --window needs LO < HI");
        return ConvertOp{K::Window, {w[0], w[1]}};
    });
    op("--clip", "X0,Y0,Z0,X1,Y1,Z1", "keep the voxels inside this world box", [](const std::string& v) {
        auto c = numbers(v, 6, "--clip");
        if (!(c[0] < c[3] && c[1] < c[4] && c[2] < c[5])) throw UsageError("convert: --clip needs X0 < X1, Y0 < Y1, Z0 < Z1");
        ConvertOp r{K::Clip, {}};
        for (int k = 0; k < 6; ++k) r.v[k] = c[size_t(k)];
        return r;
    });
    op("--resample", "S", "resample (trilinear) to voxel size S, world axes", [](const std::string& v) {
        double sz = parseNumber(v, "--resample");
        if (!(sz > 0)) throw UsageError("convert: --resample must be a positive voxel size");
        return ConvertOp{K::Resample, {sz}};
    });
    op("--prune", "", "collapse constant regions into tiles", [](const std::string&) { return ConvertOp{K::Prune, {}}; });
    op("--set-background", "V",
       "make V the background: the value outside the tree and of inactive voxels that held the old one (brume renders grids "
       "whose background is 0)",
       [](const std::string& v) { return ConvertOp{K::SetBackground, {parseNumber(v, "--set-background")}}; });
    op("--stats", "", "print what the grid holds at this point", [](const std::string&) { return ConvertOp{K::Stats, {}}; });
    if (!parseCommand(app, "convert", args)) return 0;
    std::map<const CLI::Option*, size_t> seen;  // occurrences of each operation read so far
    for (const CLI::Option* parsed : app.parse_order())
        for (const OpOption& oo : opOptions) {
            if (oo.option != parsed) continue;
            const size_t k = seen[parsed]++;
            const std::vector<std::string>& results = parsed->results();
            o.ops.push_back(oo.make(k < results.size() ? results[k] : std::string()));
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
