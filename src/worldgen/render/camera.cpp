#include <worldgen/render/camera.h>

#include <cmath>

namespace wg::render {

Vec3f Camera::direction(float px, float py) const {
  const Vec3f w = normalize(look_at - position);
  const Vec3f u = normalize(cross(w, up));  // right
  const Vec3f v = cross(u, w);              // up on the film
  const float half_h = std::tan(float(radians(fov)) * 0.5f);
  const float half_w = half_h * float(width) / float(height);
  const float sx = (2.0f * px / float(width) - 1.0f) * half_w;
  const float sy = (1.0f - 2.0f * py / float(height)) * half_h;
  return normalize(w + u * sx + v * sy);
}

CameraFrame::CameraFrame(const Camera& c) {
  m_w = normalize(c.look_at - c.position);
  m_u = normalize(cross(m_w, c.up));
  m_v = cross(m_u, m_w);
  m_half_h = std::tan(float(radians(c.fov)) * 0.5f);
  m_half_w = m_half_h * float(c.width) / float(c.height);
  m_inv_w2 = 2.0f / float(c.width);
  m_inv_h2 = 2.0f / float(c.height);
}

}  // namespace wg::render
