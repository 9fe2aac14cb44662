// Triangle meshes out: binary little-endian PLY (positions, normals, faces) and Wavefront OBJ,
// both written atomically.
#pragma once

#include <filesystem>

#include <worldgen/model/terrain.h>

namespace wg::io {

/// @brief Writes `.ply` or `.obj` by the extension. Throws InputError on another extension.
void write_mesh(const std::filesystem::path& path, const model::TriangleMesh& mesh);

}  // namespace wg::io
