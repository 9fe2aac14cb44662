// Scenes with known answers for the renderer's tests (internal to tests): baked media boxes
// and a heterogeneous cloud field whose density is a closed form of position.
#pragma once

#include <cmath>
#include <memory>

#include <worldgen/model/constant.h>
#include <worldgen/model/field.h>
#include <worldgen/render/render_scene.h>
#include <worldgen/volume/render_volume.h>
#include <worldgen/volume/volume.h>

namespace wg::render::testing {

/// @brief A cloud whose density varies smoothly and strongly: 0.05 + 0.95·(sin-product)²,
/// zero outside a sphere of radius `r` around `c` (so majorant cells differ).
class WavyCloud final : public model::Field {
 public:
  WavyCloud(Vec3d c, double r, double wavelength) : m_c(c), m_r(r), m_k(2.0 * kPi / wavelength) {}
  double density(const Vec3d& p) const {
    const Vec3d q = p - m_c;
    if (length(q) > m_r) return 0.0;
    const double s = std::sin(m_k * q.x) * std::cos(0.7 * m_k * q.y + 0.3) * std::sin(1.3 * m_k * q.z + 1.1);
    return 0.05 + 0.95 * s * s;
  }
  model::BlockClass classify(const Box3d&, model::VoxelSample&) const override { return model::BlockClass::Mixed; }
  void sample_block(const model::Block& b, model::VoxelSample* out) const override {
    for (int i = 0; i < model::kBlockDim; ++i)
      for (int j = 0; j < model::kBlockDim; ++j)
        for (int k = 0; k < model::kBlockDim; ++k) {
          const double d = density(b.first + Vec3d(i, j, k) * b.voxel);
          out[model::block_index(i, j, k)] = d > 0 ? model::VoxelSample{float(d), int32_t(model::ElementType::Cloud), 0}
                                                   : model::VoxelSample{};
        }
  }

 private:
  Vec3d m_c;
  double m_r, m_k;
};

/// @brief A smooth blob: density exp(−|p − c|²/(2 s²)), cut below 0.01.
class GaussianCloud final : public model::Field {
 public:
  GaussianCloud(Vec3d c, double s) : m_c(c), m_s(s) {}
  model::BlockClass classify(const Box3d&, model::VoxelSample&) const override { return model::BlockClass::Mixed; }
  void sample_block(const model::Block& b, model::VoxelSample* out) const override {
    for (int i = 0; i < model::kBlockDim; ++i)
      for (int j = 0; j < model::kBlockDim; ++j)
        for (int k = 0; k < model::kBlockDim; ++k) {
          const Vec3d q = b.first + Vec3d(i, j, k) * b.voxel - m_c;
          const double d = std::exp(-dot(q, q) / (2 * m_s * m_s));
          out[model::block_index(i, j, k)] = d > 0.01 ? model::VoxelSample{float(d), int32_t(model::ElementType::Cloud), 0}
                                                      : model::VoxelSample{};
        }
  }

 private:
  Vec3d m_c;
  double m_s;
};

inline std::unique_ptr<volume::BakedVolume> bake_field(const model::Field& f, const Box3d& box, double voxel) {
  return volume::bake(f, volume::Lattice::fit(box, voxel), {}, {"test", {}});
}

inline std::unique_ptr<volume::BakedVolume> bake_box(const Box3d& box, double voxel, double density, int32_t material,
                                                     model::ElementType type = model::ElementType::Cloud) {
  const model::Constant c({.density = density, .type = type, .material = material});
  return bake_field(c, box, voxel);
}

inline RenderScene empty_scene(int w, int h, Vec3f pos, Vec3f look, float fov, Vec3f sky) {
  RenderScene s;
  s.camera = {pos, look, {0, 1, 0}, fov, w, h};
  s.sky = Sky(sky, sky);
  s.geometry = std::make_unique<geometry::GeometryScene>();
  return s;
}

}  // namespace wg::render::testing
