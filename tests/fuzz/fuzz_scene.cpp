// libFuzzer target for the scene parser: any bytes give a SceneDesc or a brume::Error, nothing else
// (no other exception, no crash, no undefined behaviour under AddressSanitizer and UBSan).
#include "brume/core/error.h"
#include "brume/scene/scene.h"

#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    try {
        brume::SceneDesc s = brume::parseSceneText(std::string(reinterpret_cast<const char*>(data), size), "fuzz.json");
        (void)s;
    } catch (const brume::Error&) {
    }
    return 0;
}
