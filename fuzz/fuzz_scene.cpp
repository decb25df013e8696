// Fuzzes the scene parser: any text must either give a Scene or a SceneError, never a crash,
// a hang or an unchecked value (the sanitizers watch).
#include <cstddef>
#include <cstdint>
#include <string>

#include "scene/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const dem::Scene s = dem::parse_scene(text, "fuzz.toml");
    (void)s.effect_names();
  } catch (const dem::SceneError&) {
  }
  return 0;
}
