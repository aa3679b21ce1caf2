// The frontier's settings and the quality presets as values: what each changes, and the same change as
// the options brume bench hands to its child renders.
#include "brume/core/error.h"
#include "brume/scene/quality.h"

#include <gtest/gtest.h>

#include <string>

using namespace brume;

namespace {

std::string joined(const std::vector<std::string>& a)
{
    std::string s;
    for (const std::string& x : a) s += (s.empty() ? "" : " ") + x;
    return s;
}

const Setting& find(const std::vector<Setting>& s, const std::string& method, const std::string& label)
{
    for (const Setting& x : s)
        if (x.method == method && x.label == label) return x;
    throw std::runtime_error("no setting " + method + ", " + label);
}

} // namespace

TEST(Quality, FrontierSettingsChangeWhatTheirLabelsSay)
{
    const std::vector<Setting> lit = frontierSettings(true, false, 1, 256);
    const Setting& stride = find(lit, "transmittance cache", "cache stride 8");
    IntegratorDesc g;
    g.shadowStep = 2.0;
    stride.change.apply(g);
    EXPECT_TRUE(g.shadowCache);
    EXPECT_EQ(g.shadowCacheStride, 8);
    EXPECT_EQ(g.shadowStep, 0.0);
    EXPECT_EQ(joined(stride.change.args()), "--shadow-cache --shadow-cache-stride 8 --shadow-step 0");
    EXPECT_TRUE(stride.effortInBuild);
    EXPECT_EQ(joined(find(lit, "marched shadows", "shadow step 0.125").change.args()), "--no-shadow-cache --shadow-step 0.125");
    const std::vector<Setting> ea = frontierSettings(false, false, 1, 256);
    EXPECT_EQ(joined(find(ea, "march trilinear", "step 0.25").change.args()), "--integrator march --filter trilinear --step 0.25");
    EXPECT_EQ(joined(find(ea, "pre-integrated", "step 4").change.args()), "--integrator preintegrated --filter trilinear --step 4");
    EXPECT_EQ(joined(find(ea, "slices (object order)", "spacing 2").change.args()), "--integrator slices --filter trilinear --step 2");
    // The table reads one grid: no pre-integrated curve for two layers.
    for (const Setting& s : frontierSettings(false, false, 2, 256)) EXPECT_NE(s.method, "pre-integrated");
    // Random walks: 1, 4, 16, 64 and 256 spp.
    const std::vector<Setting> ms = frontierSettings(true, true, 1, 256);
    ASSERT_EQ(ms.size(), 5u);
    EXPECT_EQ(joined(ms.back().change.args()), "--spp 256");
    // A threshold and a seed read back bit for bit.
    IntegratorChange c;
    c.threshold = 1.0 / 3.0;
    c.seed = 101;
    EXPECT_EQ(joined(c.args()), "--threshold 0.33333333333333331 --seed 101");
}

TEST(Quality, PresetsSetEveryKnob)
{
    SceneDesc s;
    s.integrator.type = IntegratorType::March;
    s.integrator.shadowCacheStride = 8;
    applyQualityPreset("draft", s);
    EXPECT_EQ(s.integrator.type, IntegratorType::Exact);
    EXPECT_EQ(s.integrator.filter, Filter::Nearest);  // no lights: nearest is the cheaper filter
    EXPECT_EQ(s.integrator.shadowCacheStride, 4);
    EXPECT_EQ(s.integrator.threshold, 1e-3);
    EXPECT_EQ(s.integrator.spp, 4);
    s.lights.push_back({});
    applyQualityPreset("draft", s);
    EXPECT_EQ(s.integrator.filter, Filter::Trilinear);
    applyQualityPreset("preview", s);
    EXPECT_EQ(s.integrator.threshold, 1e-4);
    EXPECT_TRUE(s.integrator.shadowCache);
    EXPECT_EQ(s.integrator.shadowCacheStride, 2);
    EXPECT_EQ(s.integrator.spp, 16);
    applyQualityPreset("final", s);
    EXPECT_EQ(s.integrator.threshold, 1e-6);
    EXPECT_FALSE(s.integrator.shadowCache);
    EXPECT_EQ(s.integrator.spp, 256);
    applyQualityPreset("reference", s);
    EXPECT_EQ(s.integrator.spp, 1024);
    EXPECT_EQ(s.integrator.threshold, 0.0);
    EXPECT_FALSE(s.integrator.shadowCache);
    EXPECT_EQ(s.integrator.shadowCacheStride, 1);
    EXPECT_THROW(applyQualityPreset("best", s), UsageError);
}
