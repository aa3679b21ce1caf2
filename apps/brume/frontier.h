// The accuracy-versus-time frontier: which settings a scene's effects call for, each rendered by a child
// `brume render` (so every setting is timed by the same code path a user runs), measured against a
// reference. Shared by `brume bench` and `brume render --error`.
#pragma once
#include "brume/io/image.h"
#include "brume/scene/quality.h"

#include <string>
#include <vector>

namespace brume {

// What a scene calls for and how it is seen, read from `brume render --dry-run`.
struct SceneProbe {
    bool scattering = false, multiple = false, emission = false;
    int volumes = 0;
    int layers = 0;  // grids the rays walk (the pre-integrated march takes one)
    std::string volumeFile, grid;
    double voxelSize = 0, sigmaA = 0, densityScale = 1, g = 0;
    bool greySigma = true;
    std::string cameraType;
    double eye[3] = {}, lookAt[3] = {}, up[3] = {}, fov = 40;
};


struct Measured {
    Setting setting;
    double seconds = 0;  // render time brume reports (not counting the file's load)
    ImageError error;
};

// Path of the running brume program.
std::string selfExe();
// Runs argv, stdout and stderr together into `log`; returns the exit status (or 128 + signal).
int runProgram(const std::vector<std::string>& argv, std::string& log);

SceneProbe probeScene(const std::string& input, const std::vector<std::string>& passThrough, const std::string& res,
                      const std::string& dir);
// The reference: exact integration without early termination (single scattering: exact shadows); for
// random walks, 4 x maxSpp samples as two independent halves of 2 x maxSpp (seeds 101 and 202), averaged.
// selfError estimates the reference's own RMSE: 0 for the closed form (only float rounding), half the
// RMSE between the halves for random walks (the mean of two halves has a quarter of the difference's
// variance). seconds is the reference's render time (both halves).
struct Reference {
    Image image;
    double seconds = 0, selfError = 0;
    std::string how;
};
Reference renderReference(const std::string& input, const std::vector<std::string>& passThrough, const SceneProbe& p,
                          int maxSpp, const std::string& res, const std::string& dir);

// Renders input with `args` into path at resolution res; returns the seconds brume reports, and in
// fixedSeconds (when given) the part that does not grow with the pixel count (building transmittance
// caches). Throws IoError with the child's message on failure.
double renderTimed(const std::string& input, const std::vector<std::string>& passThrough,
                   const std::vector<std::string>& args, const std::string& res, const std::string& path,
                   double* fixedSeconds = nullptr);

} // namespace brume
