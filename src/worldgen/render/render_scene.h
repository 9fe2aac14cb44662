// The scene as the integrators see it (SPEC.md §6): camera, sky, lights, materials, render
// volumes (NanoVDB) and Embree geometry. render/ reads baked grids and geometry, never scene
// files: scene/ builds a RenderScene from a scene file.
#pragma once

#include <memory>
#include <vector>

#include <worldgen/geometry/geometry.h>
#include <worldgen/render/atmosphere.h>
#include <worldgen/render/camera.h>
#include <worldgen/render/light.h>
#include <worldgen/render/material.h>
#include <worldgen/render/sky.h>
#include <worldgen/volume/render_volume.h>

namespace wg::render {

struct RenderScene {
  Camera camera;
  Sky sky;
  Atmosphere atmosphere;  ///< air over the whole scene (disabled unless the scene asks)
  std::vector<Light> lights;
  std::vector<Material> materials;
  std::vector<std::unique_ptr<volume::RenderVolume>> volumes;
  std::unique_ptr<geometry::GeometryScene> geometry;
};

}  // namespace wg::render
