// Simulation state files (what `worldgen simulate` resumes from): the model's restore() of
// the bytes after the state file's header, on a small model built once.
#include "fuzz_common.h"

#include <stdexcept>

#include <worldgen/sim/model.h>

namespace {

wg::sim::Model& model() {
  static wg::sim::Model* m = [] {
    wg::sim::ModelSetup set;
    set.shape = {4, 3, 2, 100.0, wg::Vec3d(0.0)};
    set.lateral = wg::sim::Lateral::Periodic;
    return new wg::sim::Model(set);
  }();
  return *m;
}

}  // namespace

// WG_FUZZ_WRITE_SEED=FILE: write the model's own state there (the seed corpus's one entry)
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  if (const char* seed = std::getenv("WG_FUZZ_WRITE_SEED")) {
    const std::string bytes = model().save();
    std::ofstream(seed, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  wg::sim::Model& m = model();
  try {
    m.restore(std::string(wg::fuzz::bytes(data, size)));
  } catch (const std::invalid_argument&) {
    // the state's own refusal: simulate names the file around it
  }
  return 0;
}
