#include "input_options.h"
#include "cli.h"

namespace brume {

void addInputOptions(CLI::App& app, InputOptions& in)
{
    const int read = int(KnobTarget(&in).index());
    for (const Knob* k : optionKnobs())
        if (k->target == read) addKnobOption(app, *k, [k, &in](const std::vector<std::string>& v) { applyOption(*k, v, in); });
}

} // namespace brume
