// Majorant grids for unbiased tracking (SPEC.md §6a; pbrt-v4's `MajorantGrid`): a coarse
// dense grid over a volume's lattice whose cells bound σ_t = density·σ_t(material) (the
// largest RGB channel) everywhere inside them, kept apart from the density storage, and a
// 3D DDA that walks it along a ray as piecewise-constant segments. Empty cells cost one
// DDA step, so thin and empty regions are crossed almost for free.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <worldgen/core/math.h>

namespace wg::volume {

struct MajorantGrid {
  Vec3d origin;          ///< world position of cell (0, 0, 0)'s min corner (the lattice origin)
  double cell = 1.0;     ///< cell edge, m
  float inv_cell = 1.0f; ///< 1 / cell
  int cell_voxels = 8;   ///< cell edge in voxels
  Vec3i dims;            ///< cell counts
  std::vector<float> sigma;  ///< majorant σ̄ per cell, 1/m, index (k·dims.y + j)·dims.x + i
  float max_sigma = 0.0f;

  bool empty() const { return max_sigma <= 0.0f; }
  size_t index(int i, int j, int k) const { return (size_t(k) * size_t(dims.y) + size_t(j)) * size_t(dims.x) + size_t(i); }
  uint64_t bytes() const { return uint64_t(sigma.size()) * sizeof(float); }
};

/// @brief Walks a MajorantGrid along o + t·d (d unit) over [tmin, tmax] ∩ the grid, one cell
/// at a time (Amanatides & Woo 1987).
class MajorantDda {
 public:
  MajorantDda() = default;
  MajorantDda(const MajorantGrid& g, const Vec3f& o, const Vec3f& d, float tmin, float tmax) : m_sigma(g.sigma.data()) {
    const float inv_cell = g.inv_cell;
    const float q0[3] = {float(double(o.x) - g.origin.x) * inv_cell, float(double(o.y) - g.origin.y) * inv_cell,
                         float(double(o.z) - g.origin.z) * inv_cell};
    const float dq[3] = {d.x * inv_cell, d.y * inv_cell, d.z * inv_cell};
    const int n[3] = {g.dims.x, g.dims.y, g.dims.z};
    float inv[3];
    // clip to the grid's box
    for (int a = 0; a < 3; ++a) {
      if (dq[a] == 0.0f) {
        if (q0[a] < 0.0f || q0[a] > float(n[a])) return;
        inv[a] = 0.0f;
        continue;
      }
      inv[a] = 1.0f / dq[a];
      float t0 = -q0[a] * inv[a], t1 = (float(n[a]) - q0[a]) * inv[a];
      if (t0 > t1) std::swap(t0, t1);
      tmin = std::max(tmin, t0);
      tmax = std::min(tmax, t1);
    }
    if (!(tmin < tmax)) return;
    m_t = tmin;
    m_tmax = tmax;
    for (int a = 0; a < 3; ++a) {
      const float q = q0[a] + dq[a] * tmin;
      m_cell[a] = std::clamp(int(std::floor(q)), 0, n[a] - 1);
      m_step[a] = dq[a] > 0.0f ? 1 : (dq[a] < 0.0f ? -1 : 0);
      m_delta[a] = std::fabs(inv[a]);
      m_next[a] = m_step[a] == 0 ? 3e38f : tmin + (float(m_cell[a] + (m_step[a] > 0 ? 1 : 0)) - q) * inv[a];
      m_end[a] = m_step[a] > 0 ? n[a] : -1;
    }
    const ptrdiff_t stride[3] = {1, ptrdiff_t(n[0]), ptrdiff_t(n[0]) * ptrdiff_t(n[1])};
    for (int a = 0; a < 3; ++a) m_stride[a] = stride[a] * m_step[a];
    m_idx = ptrdiff_t(g.index(m_cell[0], m_cell[1], m_cell[2]));
    m_live = true;
  }

  /// @brief The next segment [t0, t1) with its majorant; false when the ray has left the grid.
  bool next(float& t0, float& t1, float& sigma) {
    if (!m_live) return false;
    const int a = m_next[0] < m_next[1] ? (m_next[0] < m_next[2] ? 0 : 2) : (m_next[1] < m_next[2] ? 1 : 2);
    t0 = m_t;
    t1 = std::min(m_next[a], m_tmax);
    sigma = m_sigma[m_idx];
    m_t = t1;
    m_cell[a] += m_step[a];
    m_idx += m_stride[a];
    m_next[a] += m_delta[a];
    if (t1 >= m_tmax || m_cell[a] == m_end[a]) m_live = false;
    return true;
  }
  bool live() const { return m_live; }

 private:
  const float* m_sigma = nullptr;
  ptrdiff_t m_idx = 0, m_stride[3] = {0, 0, 0};
  bool m_live = false;
  float m_t = 0.0f, m_tmax = 0.0f;
  int m_cell[3] = {0, 0, 0}, m_step[3] = {0, 0, 0}, m_end[3] = {0, 0, 0};
  float m_next[3] = {0, 0, 0}, m_delta[3] = {0, 0, 0};
};

}  // namespace wg::volume
