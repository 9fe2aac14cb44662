// OpenVDB side of volume.h. Include only from volume/ and io/ translation units that must
// touch grids: OpenVDB headers cost seconds to compile each.
#pragma once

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

/// @brief The index-to-world transform of a lattice: voxel centres at integer coordinates.
openvdb::math::Transform::Ptr make_transform(const Lattice& lattice);

}  // namespace wg::volume
