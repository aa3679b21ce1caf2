#include "brume/gpu/gpu.h"
#include "brume/convert/convert.h"
#include "brume/core/error.h"
#include "brume/volume/volume.h"
#include "commands.h"
#include "input_options.h"
#include "cli.h"

#include <cstdio>

namespace brume {

namespace {

const char* kInfoAbout =
    "A .vdb file: each grid's name, value type, class, active voxel count, index and world bounding boxes\n"
    "of the active voxels, value range (magnitude for vector grids), voxel size, leaf count and memory.\n"
    "Any other input of brume convert (.nvdb, NIfTI, NRRD, MRC/CCP4, meshes): what the converter reads from\n"
    "it, with the voxel-to-world placement. The options below say how to read it.\n";

void printGpuDevices()
{
    if (!gpuBuilt()) {
        std::printf("gpu: this brume was built without the GPU path (install libepoxy-dev and rebuild)\n");
        return;
    }
    std::vector<GpuDevice> all = listGpuDevices();
    if (all.empty()) std::printf("gpu: EGL finds no device (Mesa's software driver: apt-get install libegl-mesa0 libgl1-mesa-dri)\n");
    for (size_t i = 0; i < all.size(); ++i) {
        const GpuDevice& d = all[i];
        if (!d.usable) {
            std::printf("gpu:%zu  EGL %s  not usable: %s\n", i, d.platform.c_str(), d.problem.c_str());
            continue;
        }
        std::printf("gpu:%zu  %s | OpenGL %s | %s | EGL %s%s | max 3D texture %d", i, d.renderer.c_str(), d.version.c_str(),
                    d.vendor.c_str(), d.platform.c_str(), d.software ? " | software" : "", d.max3DTexture);
        if (d.memoryBytes > 0) std::printf(" | %.1f GiB free", d.memoryBytes / (1024.0 * 1024.0 * 1024.0));
        std::printf("\n");
    }
}

} // namespace

int infoCommand(const std::vector<std::string>& args)
{
    std::string file;
    ConvertOptions o;
    CLI::App app(kInfoAbout, "brume info");
    setUpCommand(app);
    bool devices = false;
    app.add_option("FILE", file, "a .vdb file, a DICOM folder or any input of brume convert (optional with --device)")->type_name("");
    app.add_flag("--device", devices, "list the OpenGL devices the GPU path (brume render --device gpu[:N]) finds, N first");
    addInputOptions(app, o.input);
    if (!parseCommand(app, "info", args)) return 0;
    if (devices) {
        printGpuDevices();
        if (file.empty()) return 0;
    }
    if (file.empty()) throw UsageError("info: FILE is required (or --device)");
    std::string format = "vdb";
    try {
        format = inputFormat(file, o.input.from);
    } catch (const UsageError&) {
        // neither the extension nor the content says: read it as a .vdb file, which says what it is not
    }
    if (format != "vdb") {
        for (const std::string& line : describeInput(file, o)) std::printf("%s\n", line.c_str());
        return 0;
    }
    std::vector<GridInfo> grids = inspectFile(file);
    std::printf("%s: %zu grid%s\n", file.c_str(), grids.size(), grids.size() == 1 ? "" : "s");
    for (size_t i = 0; i < grids.size(); ++i) {
        const GridInfo& g = grids[i];
        // Numbered as --grid #I picks them (a file may hold several grids of one name).
        std::printf("  #%zu '%s'  %s  %s\n", i, g.name.c_str(), g.type.c_str(), g.gridClass.c_str());
        if (g.isPoints) {
            std::printf("    points         %llu\n", g.pointCount);
            std::string attrs;
            for (const std::string& a : g.pointAttributes) attrs += (attrs.empty() ? "" : ", ") + a;
            std::printf("    attributes     %s\n", attrs.empty() ? "(none)" : attrs.c_str());
        }
        std::printf("    active voxels  %llu\n", g.activeVoxels);
        if (g.emptyBounds) {
            std::printf("    index bbox     (empty)\n    world bbox     (empty)\n");
        } else {
            std::printf("    index bbox     [%lld, %lld, %lld] .. [%lld, %lld, %lld]\n", g.indexMin[0], g.indexMin[1],
                        g.indexMin[2], g.indexMax[0], g.indexMax[1], g.indexMax[2]);
            std::printf("    world bbox     [%.6g, %.6g, %.6g] .. [%.6g, %.6g, %.6g]\n", g.worldMin[0], g.worldMin[1],
                        g.worldMin[2], g.worldMax[0], g.worldMax[1], g.worldMax[2]);
        }
        if (g.hasRange)
            std::printf("    value range    %.6g .. %.6g%s%s\n", g.valueMin, g.valueMax, g.rangeNote.empty() ? "" : " ",
                        g.rangeNote.empty() ? "" : ("(" + g.rangeNote + ")").c_str());
        else
            std::printf("    value range    n/a\n");
        if (g.hasBackground) std::printf("    background     %.6g\n", g.background);
        std::printf("    voxel size     %.6g %.6g %.6g\n", g.voxelSize[0], g.voxelSize[1], g.voxelSize[2]);
        std::printf("    leaves         %llu\n", g.leafCount);
        std::printf("    memory         %.3f MiB\n", double(g.memoryBytes) / (1024.0 * 1024.0));
    }
    return 0;
}

} // namespace brume
