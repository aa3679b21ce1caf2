// What `brume render` decided and measured, as JSON for programs (brume bench, --error, scripts):
// `--dry-run --json` prints the plan, `--stats-json FILE` writes the counters and times (docs/cli.md).
#pragma once
#include "brume/brume.h"

#include <string>
#include <vector>

namespace brume {

struct FrameFacts {
    const Camera* camera = nullptr;
    const Volume* volume = nullptr;  // the first volume, or null
    size_t volumes = 0;
    const MediumDesc* medium = nullptr;
    const RenderPlan* plan = nullptr;
    std::vector<std::string> chosen;  // lines about coefficients chosen from the volume
};

// What --explain and the JSON report of a loaded scene: its first volume and medium (none: null).
FrameFacts frameFacts(const Scene& scene);
// --explain's lines on stdout: what was chosen, the plan, and the view, volume and medium exactly (so that
// other tools, brume bench --peer, can match them).
void printExplain(const FrameFacts& f);

// The plan, the view, the first volume and its medium, and where its load's time went.
std::string planJson(const FrameFacts& f);

// The counters and times of a finished frame; written to a temporary file and renamed, so that `path`
// is whole or absent. Throws IoError.
void writeStatsJson(const std::string& path, const FrameFacts& f, const RenderStats& stats, int width, int height,
                    int threads, const std::string& output);

} // namespace brume
