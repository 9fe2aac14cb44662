// The `worldgen._worldgen` extension: one binding file per layer (noise, model, scene,
// render, sim), each forwarding to the C++ library.
#include "common.h"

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
