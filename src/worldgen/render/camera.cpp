#include <cmath>

#include <worldgen/render/render.h>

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

Vec3f Sky::radiance(const Vec3f& d) const {
  const float t = std::sqrt(std::clamp(d.y, 0.0f, 1.0f));
  return horizon * (1.0f - t) + zenith * t;
}

Vec3f Sky::ambient() const {
  // ∫ L(θ) cos θ dω / π over the hemisphere for L = horizon + (zenith − horizon)·sqrt(cos θ):
  // ∫0^1 2μ·sqrt(μ) dμ = 4/5
  return horizon + (zenith - horizon) * 0.8f;
}

}  // namespace wg::render
