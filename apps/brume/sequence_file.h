// A sequence's first pass in a file (render --sequence-file): its frames, the union of their boxes and the
// medium chosen for it, every number to 17 digits (read back bit for bit), so that a farm's tasks frame
// the sequence once (docs/farm.md).
#pragma once
#include "brume/brume.h"

#include <optional>
#include <string>

namespace brume {

// Written to a temporary file and renamed: whole or absent. Throws IoError.
void writeSequenceFile(const std::string& path, int a, int b, const std::optional<Box>& box,
                       const std::optional<ChosenCoefficients>& chosen, int chosenFrame);
// Throws IoError when `path` is not a sequence file or is one of other frames than a-b.
void readSequenceFile(const std::string& path, int a, int b, std::optional<Box>& box, std::optional<ChosenCoefficients>& chosen,
                      int& chosenFrame);

} // namespace brume
