// The GPU path where brume was built without libepoxy: every entry says so.
#include "brume/core/error.h"
#include "brume/gpu/gpu.h"

namespace brume {
namespace {
[[noreturn]] void notBuilt() { throw UsageError("--device gpu: this brume was built without the GPU path (install libepoxy-dev and rebuild)"); }
}
struct GpuRenderer::Impl {};
bool gpuBuilt() { return false; }
std::vector<GpuDevice> listGpuDevices() { return {}; }
std::vector<std::string> gpuExplain(const RenderPlan&, const GpuOptions&) { notBuilt(); }
GpuRenderer::GpuRenderer(const RenderPlan&, const GpuOptions&) { notBuilt(); }
GpuRenderer::~GpuRenderer() = default;
Image GpuRenderer::render(const Camera&, const FilmDesc&, RenderStats&) { notBuilt(); }
const GpuRenderer::Facts& GpuRenderer::facts() const { notBuilt(); }
std::vector<float> GpuRenderer::probe(const std::vector<Coord>&) { notBuilt(); }
} // namespace brume
