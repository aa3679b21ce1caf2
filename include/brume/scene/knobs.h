// The knobs of a scene, declared once: each with its key in the scene file, its command-line option, its
// type, default, help and what it sets. The scene file's reader (scene.cpp) walks this table, the command
// line's options are declared from it (apps/brume), and docs/scene-format.md and docs/cli.md are checked
// against it (SceneFormat.DocsListEveryKey, tests/cli_docs_test.sh). A new knob is one entry here plus the
// field it sets and the code that reads the field.
#pragma once
#include "brume/scene/scene.h"
#include "brume/volume/input.h"

#include <functional>
#include <string>
#include <variant>
#include <vector>

namespace brume {

// What a knob sets: the scene, or one object in it. The scene file sets a volume's (its medium's, its
// reading's), a light's, a mesh's, a camera key's or an isosurface's knobs on that object; the command line
// sets a volume's on every volume of the scene.
using KnobTarget = std::variant<SceneDesc*, VolumeDesc*, InputOptions*, LightDesc*, MeshDesc*, SurfaceMaterial*, CameraKey*, IsoSurface*>;

enum class KnobType {
    Number,    // a finite number; `positive`: > 0; lo < hi: in [lo, hi]
    Integer,   // a whole number in [lo, hi]
    Integers,  // `count` whole numbers in [lo, hi]: [x, y, z] or "X,Y,Z"
    Numbers,   // `count` numbers (0: one or more): [a, b] or "A,B"; `positive`: each > 0
    Color,     // [r, g, b] or one number meaning grey; "R,G,B" or "G"
    Text,
    Path,      // text; in a scene file, relative to the scene file's folder
    Names,     // ["a", "b"] or "a,b"
    Choice,    // one of `choices` (each a name and its aliases)
    Flag,      // true or false; on the command line a flag that gives `flagValue`
    Object,    // an object with knobs of its own
    Array,     // an array of such objects
};

// A value as the scene file or the command line gives it, checked against its knob's type.
struct KnobValue {
    std::vector<double> numbers;  // Number, Integer, Integers, Numbers, Color (3)
    std::string text;             // Text, Path (resolved), Choice (the canonical name); otherwise as given
    std::vector<std::string> names;
    int choice = -1;  // Choice: the index of the name given
    bool flag = false;
    int index = 0;    // a repeatable option: which of its values (0: the first)
    std::string where;   // for messages: "--step", or "scene.json: integrator.step"
    std::string folder;  // the scene file's folder ("" on the command line): where its relative paths start

    double number() const { return numbers.at(0); }
    long integer() const { return long(numbers.at(0)); }
    glm::dvec3 vec3() const { return {numbers.at(0), numbers.at(1), numbers.at(2)}; }
};

struct Knob {
    const char* key = nullptr;     // in the scene file, within its object; null: command line only
    const char* option = nullptr;  // CLI11 names ("-o,--output"); null: scene file only
    const char* value = "";        // --help's value name, and the command line's form in messages
    const char* help = "";         // --help's text
    const char* def = "";          // --help's default; empty: none shown
    const char* group = nullptr;   // --help's group; null: its object's
    KnobType type = KnobType::Number;
    double lo = 0, hi = 0;
    int count = 0;
    bool positive = false;
    std::vector<std::vector<std::string>> choices;
    bool flagValue = true;
    bool repeatable = false;  // on the command line: every value is applied, in order; otherwise the last
    bool required = false;    // in the scene file
    bool nonEmpty = false;    // an Array that must hold one element or more
    const char* only = nullptr;  // in an object with a "type" choice: the type it belongs to; null: all
    int target = 0;              // the KnobTarget alternative that `apply` sets
    std::function<void(const KnobValue&, KnobTarget)> apply;
    std::vector<Knob> knobs;                   // Object, Array: the object's knobs, in the order they apply
    std::function<KnobTarget(KnobTarget)> at;  // Object: what its knobs set; Array: appends an element, returns it

    // The long option name ("--output"), or "" for none.
    std::string longName() const;
    // Fluent setters for the table (src/scene/knob_table.cpp).
    Knob&& in(const char* g) && { group = g; return std::move(*this); }
    Knob&& range(double l, double h) && { lo = l; hi = h; return std::move(*this); }
    Knob&& counted(int n) && { count = n; return std::move(*this); }
    Knob&& positiveOnly() && { positive = true; return std::move(*this); }
    Knob&& of(std::vector<std::vector<std::string>> c) && { choices = std::move(c); return std::move(*this); }
    Knob&& gives(bool b) && { flagValue = b; return std::move(*this); }
    Knob&& repeated() && { repeatable = true; return std::move(*this); }
    Knob&& needed() && { required = true; return std::move(*this); }
    Knob&& notEmpty() && { nonEmpty = true; return std::move(*this); }
    Knob&& forType(const char* t) && { only = t; return std::move(*this); }
    Knob&& defaults(const char* d) && { def = d; return std::move(*this); }
    // Sets `apply`, for a knob of T.
    template <class T, class F>
    Knob&& sets(F f) &&
    {
        target = int(KnobTarget(static_cast<T*>(nullptr)).index());
        apply = [f](const KnobValue& v, KnobTarget t) { f(v, *std::get<T*>(t)); };
        return std::move(*this);
    }
};

// The --help group of the integration options (the command line adds its own flags to it).
constexpr const char* kIntegrationGroup = "Integration";

// The scene file's top-level object: its knobs are the file's sections.
const Knob& sceneKnobs();
// The command line's option groups, in the order --help lists them; the knobs with an option, grouped so
// (in the table's order within a group: the order the options apply in).
const std::vector<const char*>& optionGroups();
const std::vector<const Knob*>& optionKnobs();
// The knob whose option names include `name` ("-o", "--output"), or null.
const Knob* findKnob(const std::string& name);

// The names of a choice's alternatives, for messages: `quoted` "\"a\", \"b\" or \"c\"", else "a, b or c".
std::string choiceList(const Knob& knob, bool quoted);
// Sets an option's values on the scene (on every volume for a volume's knob); throws UsageError naming it.
void applyOption(const Knob& knob, const std::vector<std::string>& texts, SceneDesc& scene);
// The same for a knob of how a file is read (brume convert, info, slice).
void applyOption(const Knob& knob, const std::vector<std::string>& texts, InputOptions& read);

} // namespace brume
