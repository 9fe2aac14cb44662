// Triangle meshes out: binary little-endian PLY (positions, normals, colours, faces),
// Wavefront OBJ and glTF 2.0 binary (.glb, through tinygltf), all written atomically.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <worldgen/core/mesh.h>
#include <worldgen/io/export.h>

namespace wg::io {

struct MeshExport {
  /// .ply and .obj: the file's up axis (export.h); .glb is y up by the glTF specification
  /// whatever this says (importers turn it: Blender's to z up)
  UpAxis up = UpAxis::Y;
  std::vector<Vec3f> colors;  ///< per vertex, linear RGB in [0, 1], or empty
  std::string name = "terrain";
};

/// @brief Writes `.ply`, `.obj` or `.glb` by the extension. Throws InputError on another.
void write_mesh(const std::filesystem::path& path, const TriangleMesh& mesh, const MeshExport& options = {});

/// @brief A point cloud with named per-point float properties (e.g. velocity, diameter).
struct PointCloud {
  std::vector<float> positions;  ///< x y z per point
  std::vector<std::string> property_names;
  std::vector<float> properties;  ///< property_names.size() floats per point
  std::string comment;
};

/// @brief Writes a points-only binary PLY (an `element vertex` with x y z and the named float
/// properties, no faces) atomically: Blender, MeshLab and Houdini open it as a point cloud.
void write_points_ply(const std::filesystem::path& path, const PointCloud& points);

/// @brief Reads a `.ply` (ASCII or binary little-endian; vertex x y z [nx ny nz], faces as
/// index lists, polygons fanned) or `.obj` (v, vn, f with any of v, v/t, v//n, v/t/n;
/// negative indices). Throws InputError naming the file and the line or element on bad data.
TriangleMesh read_mesh(const std::filesystem::path& path);

/// @brief The vertex positions of a `.ply`, faces or not (a point cloud such as
/// write_points_ply's); InputError as read_mesh.
std::vector<Vec3f> read_ply_points(const std::filesystem::path& path);

enum class MeshFormat { Ply, Obj };

/// @brief The same from bytes in memory; `name` is what messages call the source.
TriangleMesh parse_mesh(std::string_view bytes, MeshFormat format, const std::string& name);

}  // namespace wg::io
