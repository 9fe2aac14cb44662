// OpenVDB side of volume.h. Include only from volume/ and io/ translation units that must
// touch grids: OpenVDB headers cost seconds to compile each.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include <openvdb/openvdb.h>

#include <worldgen/volume/volume.h>

namespace wg::volume {

struct Grids {
  openvdb::FloatGrid::Ptr density;
  openvdb::Int32Grid::Ptr type;
  openvdb::Int32Grid::Ptr material;
};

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
