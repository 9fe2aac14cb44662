// Scene files: TOML parsing (toml++) and every key's validation, as `worldgen build` reads them.
#include "fuzz_common.h"

#include <worldgen/scene/scene.h>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    wg::scene::parse_scene(std::string(wg::fuzz::bytes(data, size)), "fuzz.toml");
  } catch (const wg::InputError& e) {
    wg::fuzz::check_refusal(e, "fuzz.toml");
  }
  return 0;
}
