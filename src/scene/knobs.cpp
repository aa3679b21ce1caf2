// The command line's side of the knobs: values read from text and set on the scene. The table is in
// knob_table.cpp; the scene file's side in scene.cpp.
#include "brume/scene/knobs.h"
#include "brume/core/error.h"
#include "brume/core/parse.h"

#include <stdexcept>
#include <sstream>

namespace brume {

std::string Knob::longName() const
{
    if (!option) return "";
    const std::string names = option;
    return names.substr(names.rfind(',') + 1);
}

std::string choiceList(const Knob& knob, bool quoted)
{
    std::string out;
    for (size_t i = 0; i < knob.choices.size(); ++i) {
        if (i) out += i + 1 == knob.choices.size() ? " or " : ", ";
        out += quoted ? "\"" + knob.choices[i][0] + "\"" : knob.choices[i][0];
    }
    return out;
}

namespace {

std::string fmt(double v)
{
    std::ostringstream s;
    s << v;
    return s.str();
}

// A value from the command line's text; every error is a UsageError naming the option.
KnobValue textValue(const Knob& k, const std::string& text, const std::string& where)
{
    KnobValue v;
    v.where = where;
    v.text = text;  // as given, for messages (a choice's canonical name below)
    auto expected = [&]() -> UsageError { return UsageError(where + ": expected " + k.value + ", got '" + text + "'"); };
    switch (k.type) {
    case KnobType::Number: {
        const double d = parseNumber(text, where);
        if (k.positive && !(d > 0)) throw UsageError(where + ": expected a positive number, got '" + text + "'");
        if (k.lo < k.hi && !(d >= k.lo && d <= k.hi)) throw UsageError(where + ": expected a number in [" + fmt(k.lo) + ", " + fmt(k.hi) + "], got '" + text + "'");
        v.numbers = {d};
        break;
    }
    case KnobType::Integer: v.numbers = {double(parseInteger(text, where, long(k.lo), long(k.hi)))}; break;
    case KnobType::Integers:
    case KnobType::Numbers: {
        std::vector<std::string> parts;
        std::stringstream ss(text);
        for (std::string p; std::getline(ss, p, ',');) parts.push_back(p);
        if ((k.count && int(parts.size()) != k.count) || text.empty() || text.back() == ',') throw expected();
        for (const std::string& p : parts) {
            const double d = k.type == KnobType::Integers ? double(parseInteger(p, where, long(k.lo), long(k.hi))) : parseNumber(p, where);
            if (k.positive && !(d > 0)) throw UsageError(where + ": expected positive numbers, got '" + text + "'");
            v.numbers.push_back(d);
        }
        break;
    }
    case KnobType::Color: {
        const auto c = parseColor(text, where);
        v.numbers = {c[0], c[1], c[2]};
        break;
    }
    case KnobType::Text:
    case KnobType::Path: break;
    case KnobType::Names: {
        std::stringstream ss(text);
        for (std::string n; std::getline(ss, n, ',');) v.names.push_back(n);
        break;
    }
    case KnobType::Choice:
        for (size_t i = 0; i < k.choices.size() && v.choice < 0; ++i)
            for (const std::string& name : k.choices[i])
                if (name == text) v.choice = int(i);
        if (v.choice < 0) throw UsageError(where + ": expected " + choiceList(k, false) + ", got '" + text + "'");
        v.text = k.choices[size_t(v.choice)][0];
        break;
    case KnobType::Flag: v.flag = k.flagValue; break;
    case KnobType::Object:
    case KnobType::Array: throw UsageError(where + ": not an option");
    }
    return v;
}

template <class Target>
void applyEach(const Knob& k, const std::vector<std::string>& texts, Target* target)
{
    const std::string where = k.longName();
    const std::vector<std::string> flagText{""};
    const std::vector<std::string>& given = k.type == KnobType::Flag ? flagText : texts;
    const size_t first = k.repeatable ? 0 : given.size() - 1;
    for (size_t i = first; i < given.size(); ++i) {
        KnobValue v = textValue(k, given[i], where);
        v.index = int(i - first);
        try {
            k.apply(v, target);
        } catch (const ValueError& e) {
            throw UsageError(e.what());
        }
    }
}

} // namespace

void applyOption(const Knob& k, const std::vector<std::string>& texts, SceneDesc& s)
{
    const std::string name = k.longName();
    if (k.type != KnobType::Flag && texts.empty()) throw UsageError(name + ": expected a value");
    if (k.target == int(KnobTarget(&s).index())) return applyEach(k, texts, &s);
    const bool volume = k.target == int(KnobTarget(static_cast<VolumeDesc*>(nullptr)).index());
    const bool read = k.target == int(KnobTarget(static_cast<InputOptions*>(nullptr)).index());
    if (!volume && !read) throw UsageError(name + ": not an option of the scene");
    if (s.volumes.empty()) throw UsageError("render: the scene has no volume for " + name);
    for (VolumeDesc& d : s.volumes) {
        if (volume) applyEach(k, texts, &d);
        else applyEach(k, texts, &d.read);
    }
}

void applyOption(const Knob& k, const std::vector<std::string>& texts, InputOptions& read)
{
    if (k.target != int(KnobTarget(&read).index())) throw UsageError(k.longName() + ": not an option of how a file is read");
    applyEach(k, texts, &read);
}

namespace {

void collect(const Knob& k, std::vector<const Knob*>& out)
{
    if (k.option) out.push_back(&k);
    for (const Knob& c : k.knobs) collect(c, out);
}

} // namespace

const std::vector<const Knob*>& optionKnobs()
{
    static const std::vector<const Knob*> list = [] {
        std::vector<const Knob*> all;
        collect(sceneKnobs(), all);
        // Grouped as --help shows them, in the table's order within a group (the order options apply in).
        std::vector<const Knob*> sorted;
        for (const char* g : optionGroups())
            for (const Knob* k : all)
                if (k->group == std::string(g)) sorted.push_back(k);
        if (sorted.size() != all.size()) throw std::logic_error("a knob's option has no group of optionGroups()");
        return sorted;
    }();
    return list;
}

const Knob* findKnob(const std::string& name)
{
    for (const Knob* k : optionKnobs()) {
        const std::string names = k->option;
        const size_t at = names.find(name);
        if (at != std::string::npos && (at + name.size() == names.size() || names[at + name.size()] == ',') &&
            (at == 0 || names[at - 1] == ','))
            return k;
    }
    return nullptr;
}

} // namespace brume
