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

}  // namespace wg::render
