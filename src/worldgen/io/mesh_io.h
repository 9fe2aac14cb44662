// Triangle meshes out: binary little-endian PLY (positions, normals, faces) and Wavefront OBJ,
// both written atomically.
#pragma once

#include <filesystem>

#include <worldgen/core/mesh.h>

namespace wg::io {

/// @brief Writes `.ply` or `.obj` by the extension. Throws InputError on another extension.
void write_mesh(const std::filesystem::path& path, const TriangleMesh& mesh);

/// @brief Reads a `.ply` (ASCII or binary little-endian; vertex x y z [nx ny nz], faces as
/// index lists, polygons fanned) or `.obj` (v, vn, f with any of v, v/t, v//n, v/t/n;
/// negative indices). Throws InputError naming the file and the line or element on bad data.
TriangleMesh read_mesh(const std::filesystem::path& path);

}  // namespace wg::io
