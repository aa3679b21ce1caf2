// The options that set part of a scene, as `brume render` takes them over a scene file: each declared once
// with its name, value, help, default and what it sets. apps/brume declares them to CLI11 (its --help,
// checked against docs/cli.md); a caller in code applies them the same way.
#pragma once
#include "brume/scene/scene.h"

#include <string>
#include <vector>

namespace brume {

// One option that sets part of the scene: declared once, with its name, value, help, default and what it
// sets (applied over the scene file's values, after a --quality preset).
struct SceneOption {
    const char* names;  // CLI11 names: "-o,--output"
    const char* value;  // shown in --help
    const char* group;
    const char* help;
    const char* def;    // shown in --help; empty: none
    bool repeatable;    // every value is applied; otherwise the last
    void (*apply)(const std::vector<std::string>& values, SceneDesc& s);
};

// The --help group of the integration options (the command line adds its own flags to it).
constexpr const char* kIntegrationGroup = "Integration";

// Every option, in the order --help lists them; the one whose names include `name` ("-o", "--output"), or null.
const std::vector<SceneOption>& sceneOptions();
const SceneOption* findSceneOption(const std::string& name);

} // namespace brume
