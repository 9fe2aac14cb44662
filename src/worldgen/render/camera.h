// The pinhole camera (SPEC.md §6): rays from the eye through the pixel grid, vertical field
// of view, image row 0 at the top; image right is normalize(cross(forward, up)).
#pragma once

#include <worldgen/core/math.h>

namespace wg::render {

struct Ray {
  Vec3f o, d;  ///< origin and unit direction
  Vec3f at(float t) const { return o + d * t; }
};

/// @brief Pinhole camera; `fov` vertical in degrees.
struct Camera {
  Vec3f position{0, 0, 0}, look_at{0, 0, 1}, up{0, 1, 0};
  float fov = 45.0f;
  int width = 640, height = 360;
  /// @brief Unit direction through film point (px, py) in pixels (0, 0 = top-left corner).
  Vec3f direction(float px, float py) const;
};

/// @brief A camera's frame, computed once: direction() without the trigonometry.
struct CameraFrame {
  explicit CameraFrame(const Camera& c);
  Vec3f direction(float px, float py) const {
    const float sx = (px * m_inv_w2 - 1.0f) * m_half_w, sy = (1.0f - py * m_inv_h2) * m_half_h;
    return normalize(m_w + m_u * sx + m_v * sy);
  }

 private:
  Vec3f m_w, m_u, m_v;
  float m_half_w, m_half_h, m_inv_w2, m_inv_h2;
};

}  // namespace wg::render
