// Geometric objects traced with Embree 3 (SPEC.md §1, §6): spheres, planes, boxes, triangle
// meshes (and terrain meshes). The device is wrapped in RAII with its error callback
// installed first (Embree's `minimal` tutorial); no Embree header leaks out of geometry/.
#pragma once

#include <cstdint>
#include <memory>

#include <worldgen/core/math.h>
#include <worldgen/core/mesh.h>

namespace wg::geometry {

struct SurfaceHit {
  float t = 0.0f;         ///< distance along the (unit) ray direction
  Vec3f normal;           ///< unit shading normal, as authored (not flipped toward the ray)
  int32_t material = -1;  ///< -1: no hit
  bool hit() const { return material >= 0; }
};

/// @brief An Embree scene of objects. Build with add_*, then commit(); intersect() and
/// occluded() are thread-safe after commit.
class GeometryScene {
 public:
  GeometryScene();
  ~GeometryScene();
  GeometryScene(const GeometryScene&) = delete;
  GeometryScene& operator=(const GeometryScene&) = delete;

  void add_sphere(const Vec3f& center, float radius, int32_t material);
  /// @brief An infinite plane through `point` with normal `normal` (analytic user geometry).
  void add_plane(const Vec3f& point, const Vec3f& normal, int32_t material);
  void add_box(const Box3f& box, int32_t material);
  void add_mesh(const TriangleMesh& mesh, int32_t material);
  void commit();
  size_t object_count() const;

  /// @brief Nearest hit in (tmin, tmax) along o + t·d, d of unit length.
  SurfaceHit intersect(const Vec3f& o, const Vec3f& d, float tmin, float tmax) const;
  /// @brief Whether anything lies in (tmin, tmax) along the ray.
  bool occluded(const Vec3f& o, const Vec3f& d, float tmin, float tmax) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> m;
};

}  // namespace wg::geometry
