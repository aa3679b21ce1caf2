// Frame numbers in file names (render --frames and --turntable, merge, farm), and the parts of a frame that
// render --tile writes and brume merge assembles.
#pragma once
#include "brume/io/image.h"

#include <string>
#include <vector>

namespace brume {

// The frames A-B (or one frame A) of --frames, A <= B; a UsageError naming `option` and the text otherwise.
struct FrameRange {
    int first = 0, last = 0;
};
FrameRange parseFrames(const std::string& text, const std::string& option);

// Whether `path` has a run of '#' or a $F / $Fn (Houdini's spelling) to put a frame number in.
bool hasFramePattern(const std::string& path);
// `path` with frame f in place of its last run of '#' (zero-padded to the run's length) or its last $F / $Fn
// (padded to n digits), whichever comes later; a path with neither gets ".%04d" before its extension.
std::string frameFile(const std::string& path, int f);

// EXR header attributes under this prefix are a frame's counters and times (render_cmd's stampImage):
// numbers that brume merge sums over the parts.
constexpr const char* kStatsPrefix = "brume/stats/";

// The frame the parts of one frame make (render --tile): the same display window and channels, data windows
// that cover it exactly once. Pixels are copied as they are; the counters and times are summed, the other
// attributes are the first part's (without its "brume/tile"). Throws ValueError naming `names[i]` when
// they do not fit together.
Image mergeParts(const std::vector<Image>& parts, const std::vector<std::string>& names);

} // namespace brume
