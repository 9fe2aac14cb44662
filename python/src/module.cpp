// The `worldgen._worldgen` extension: one binding file per layer (noise, model, scene,
// render, sim), each forwarding to the C++ library.
#include "common.h"

#include <fmt/format.h>

namespace wgpy {

void require_same_shape(const char* what, std::initializer_list<std::vector<size_t>> shapes) {
  const std::vector<size_t>& first = *shapes.begin();
  for (const auto& s : shapes)
    if (s != first) throw nb::value_error(fmt::format("{}: the arrays must have one shape", what).c_str());
}

}  // namespace wgpy

NB_MODULE(_worldgen, m) {
  m.doc() = "World Generator: natural environments as sparse voxel volumes, rendered and simulated";
  wgpy::bind_errors(m);
  nb::module_ noise = m.def_submodule("noise", "Improved Perlin noise and fractal sums over numpy arrays (SPEC §2, §3)");
  wgpy::bind_noise(noise);
  nb::module_ model = m.def_submodule("model", "The models' parameters and their fields over numpy arrays");
  wgpy::bind_model(model);
  wgpy::bind_scene(m);
  wgpy::bind_render(m);
  wgpy::bind_sim(m);
}
