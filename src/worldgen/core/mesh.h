// An indexed triangle mesh with per-vertex normals: what terrains export, meshes load into,
// and geometry/ hands to Embree.
#pragma once

#include <cstdint>
#include <vector>

#include <worldgen/core/math.h>

namespace wg {

struct TriangleMesh {
  std::vector<Vec3f> positions;
  std::vector<Vec3f> normals;     ///< one per position, or empty (flat shading)
  std::vector<uint32_t> indices;  ///< three per triangle, counter-clockwise seen from the front
};

}  // namespace wg
