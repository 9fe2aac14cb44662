#include <worldgen/render/surfaces.h>

namespace wg::render {

namespace {
constexpr float kVolumeOffset = 0.05f;  // voxels
}

SurfaceInteraction find_surface(const RenderScene& scene, const Vec3f& o, const Vec3f& d, float tmin, float tmax, bool inside_water,
                                volume::Filter filter) {
  SurfaceInteraction si;
  float t_end = tmax;
  if (scene.geometry) {
    const geometry::SurfaceHit gh = scene.geometry->intersect(o, d, tmin, tmax);
    if (gh.hit()) {
      t_end = gh.t;
      si.t = gh.t;
      si.n = gh.normal;
      si.material = gh.material;
      si.offset = 1e-4f * (1.0f + gh.t);
    }
  }
  const volume::MarchOptions opt{.water_medium = false, .find_surface = true, .inside_water = inside_water, .filter = filter};
  for (const auto& v : scene.volumes) {
    if (!v->has_surfaces()) continue;
    const volume::SurfaceCrossing c = v->march(o, d, tmin, t_end, nullptr, opt);
    if (c.hit() && c.t < t_end) {
      t_end = c.t;
      si.t = c.t;
      si.n = c.normal;
      si.material = c.material;
      si.water = c.type == int32_t(model::ElementType::Water);
      si.offset = kVolumeOffset * float(v->lattice().voxel);
    }
  }
  si.p = o + d * si.t;
  return si;
}

bool surface_between(const RenderScene& scene, const Vec3f& o, const Vec3f& d, float tmax, bool inside_water, volume::Filter filter) {
  if (scene.geometry && scene.geometry->occluded(o, d, 0.0f, tmax)) return true;
  const volume::MarchOptions opt{.water_medium = false, .find_surface = true, .inside_water = inside_water, .filter = filter};
  for (const auto& v : scene.volumes)
    if (v->has_surfaces() && v->march(o, d, 0.0f, tmax, nullptr, opt).hit()) return true;
  return false;
}

}  // namespace wg::render
