// `brume render`'s options: the scene's knobs (scene/knobs.h, one table with the scene file's keys), the
// rest of the command line, and how they apply over a scene file's values.
#pragma once
#include "brume/brume.h"
#include "brume/gpu/gpu.h"
#include "brume/scene/knobs.h"
#include "brume/volume/input.h"

#include <CLI/CLI.hpp>

#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace brume {


// What the command line asked for.
struct RenderArgs {
    std::string input;
    std::vector<std::pair<const Knob*, std::vector<std::string>>> values;  // the scene's knobs given, in declaration order
    std::string quality, error, statsJson;
    std::string device = "cpu", gpuFormat = "r32f", gpuFilter = "exact";
    int turntable = 0;
    std::string frames;  // --frames A-B
    bool resume = false;
    std::string commandLine;  // as given, for the EXR header
    std::string tile;         // --tile I/N
    std::optional<int> onlyFrame;  // --frame F: one frame of the --frames sequence
    std::string sequenceFile;      // --sequence-file: the sequence's first pass, stored
    int tileIndex = 0, tileCount = 0;  // tileCount 0: the whole frame
    int threads = 0;
    bool quiet = false, explain = false, strict = false, dryRun = false, json = false;

    bool given(const char* name) const;
    bool fromScene() const;  // FILE is a scene file
};

// Declares every render option on `app`, reading into `ra`.
void declareRenderOptions(CLI::App& app, RenderArgs& ra);
// The GPU options from --device and --gpu-*; nullopt for the CPU.
std::optional<GpuOptions> gpuOptions(const RenderArgs& ra);

// The scene to load: the scene file (or FILE on its own) with a --quality preset and the options given
// applied over it, checked; `frame`: the frame a keyframed camera is placed at by --eye, --look-at or --fov.
SceneDesc sceneFromArgs(const RenderArgs& ra, std::optional<int> frame);
// How loadScene reads it, for `frame` of a sequence (or none).
LoadOptions loadOptions(const RenderArgs& ra, std::optional<int> frame);

} // namespace brume
