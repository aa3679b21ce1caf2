#include "cli.h"
#include "brume/core/error.h"

#include <algorithm>
#include <cstdio>
#include <memory>
#include <sstream>

namespace brume {
namespace {

constexpr int kColumn = 34, kWidth = 110;

// brume's help layout: "--name VALUE", the help wrapped to the terminal's usual width, the default last.
class Formatter : public CLI::Formatter {
public:
    std::string make_option_opts(const CLI::Option* opt) const override
    {
        return opt->get_type_size() != 0 && !opt->get_type_name().empty() ? " " + opt->get_type_name() : std::string();
    }
    std::string make_option_desc(const CLI::Option* opt) const override
    {
        std::string text = opt->get_description();
        if (!opt->get_default_str().empty()) text += " (default " + opt->get_default_str() + ")";
        std::string out, line;
        std::istringstream words(text);
        for (std::string w; words >> w;) {
            if (!line.empty() && int(line.size() + 1 + w.size()) > kWidth - kColumn) {
                out += line + "\n";
                line.clear();
            }
            line += (line.empty() ? "" : " ") + w;
        }
        return out + line;
    }
};

} // namespace

void setUpCommand(CLI::App& app)
{
    app.formatter(std::make_shared<Formatter>());
    app.get_formatter()->column_width(kColumn);
    app.get_formatter()->label("REQUIRED", "(required)");
    app.set_help_flag("-h,--help", "this text");
}

bool parseCommand(CLI::App& app, const std::string& cmd, const std::vector<std::string>& args)
{
    std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 takes them last first
    try {
        app.parse(reversed);
    } catch (const CLI::CallForHelp&) {
        std::fputs(app.help().c_str(), stdout);
        return false;
    } catch (const CLI::ParseError& e) {
        std::string what = e.what();
        what.erase(std::remove(what.begin(), what.end(), '\n'), what.end());
        throw UsageError(cmd + ": " + what + " (try 'brume " + cmd + " --help')");
    }
    return true;
}

CLI::Option* addKnobOption(CLI::App& app, const Knob& k, std::function<void(const std::vector<std::string>&)> given)
{
    CLI::Option* o = k.type == KnobType::Flag
                         ? app.add_flag_function(k.option, [given](int64_t) { given({}); }, k.help)
                         : app.add_option_function<std::vector<std::string>>(k.option, given, k.help)->type_name(k.value)->allow_extra_args(false);
    o->group(k.group);
    if (*k.def) o->default_str(k.def);
    return o;
}

} // namespace brume
