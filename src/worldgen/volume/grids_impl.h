// OpenVDB side of volume.h. Include only from volume/ and io/ translation units that must
// touch grids: OpenVDB headers cost seconds to compile each.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <openvdb/openvdb.h>

#include <worldgen/volume/volume.h>

namespace wg::volume {

/// @brief A voxel's class as one 16-bit code: an index into its volume's table of
/// (type, material) pairs (docs/decisions.md 60). Code 0 (type 0, material 0) is where
/// nothing is stored; every other code is held by some stored voxel.
using CodeTree = openvdb::tree::Tree4<int16_t, 5, 4, 3>::Type;
using CodeGrid = openvdb::Grid<CodeTree>;
inline constexpr size_t kMaxVoxelClasses = 32768;  // codes 0 … 32767

/// @brief A baked volume in memory: 4 + 2 bytes a stored voxel. `code` has the active voxels of
/// `density` (it may be pruned into coarser tiles on its own); `classes[code]` is their
/// (type, material), sorted after code 0's. The files' `type` and `material` int32 grids are
/// expanded from them when written (expand()).
struct Grids {
  openvdb::FloatGrid::Ptr density;
  CodeGrid::Ptr code;
  std::vector<VoxelClass> classes;
};

/// @brief What expand() makes of a code grid.
enum class ClassField { Type, Material };
/// @brief An int32 grid over `g.code`'s topology holding each voxel's type or material
/// (pruned, with the code grid's transform; the name is the caller's).
openvdb::Int32Grid::Ptr expand(const Grids& g, ClassField field);

/// @brief openvdb::initialize(), once per process.
void ensure_openvdb();

/// @brief The grids and file metadata of a .vdb file that may be corrupt or hostile.
struct UntrustedVdb {
  openvdb::GridPtrVec grids;
  openvdb::MetaMap::Ptr meta;
  std::string version;  ///< the file's format version, as OpenVDB states it ("224/8.2.0")
};

/// @brief Reads the grid named `*grid` (all grids when null) of `path` in a child process
/// (vdb_isolated.cpp): a file that would crash, hang or exhaust OpenVDB's reader is an
/// InputError `FILE: corrupt or unreadable OpenVDB file (…)`, never a signal; grids whose
/// recorded size exceeds `budget` bytes (0: no bound) are refused before they are read.
UntrustedVdb read_untrusted_vdb(const std::filesystem::path& path, const std::string* grid, uint64_t budget);

/// @brief The checks read_untrusted_vdb() makes before any OpenVDB reader sees the bytes
/// (magic, versions, metadata, grid descriptors and offsets, registered types), on bytes in
/// memory: throws InputError naming `name` where they fail. For the fuzz target.
void check_vdb_header(std::string_view bytes, const std::string& name);

/// @brief The index-to-world transform of a lattice: voxel centres at integer coordinates.
openvdb::math::Transform::Ptr make_transform(const Lattice& lattice);

}  // namespace wg::volume
