#include <worldgen/io/vdb_io.h>

#include <sstream>

#include <openvdb/io/File.h>

#include <worldgen/core/atomic_file.h>
#include <worldgen/core/error.h>
#include <worldgen/volume/grids_impl.h>

namespace wg::io {

namespace fs = std::filesystem;

namespace {
std::string join(const std::vector<std::string>& v, char sep) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? std::string(1, sep) : std::string()) + v[i];
  return s;
}
}  // namespace

void write_vdb(const fs::path& path, const volume::BakedVolume& v, const VdbFileInfo& info) {
  volume::ensure_openvdb();
  const volume::Grids& g = v.grids();
  openvdb::GridPtrVec grids{g.density, g.type, g.material};
  openvdb::MetaMap meta;
  meta.insertMeta("worldgen:volume", openvdb::StringMetadata(v.name()));
  meta.insertMeta("worldgen:materials", openvdb::StringMetadata(join(info.materials, '\n')));
  std::vector<std::string> types;
  for (int t = 0; t < model::kElementTypeCount; ++t) types.emplace_back(model::element_type_name(model::ElementType(t)));
  meta.insertMeta("worldgen:types", openvdb::StringMetadata(join(types, '\n')));
  for (const auto& [k, val] : info.extra) meta.insertMeta("worldgen:" + k, openvdb::StringMetadata(val));
  AtomicFile file(path);
  try {
    openvdb::io::File out(file.temp_path().string());
    out.setCompression(openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK);
    out.write(grids, meta);
    out.close();
  } catch (const openvdb::Exception& e) {
    throw std::runtime_error(fmt::format("{}: cannot write: {}", path.string(), e.what()));
  }
  file.commit();
}

std::string describe_vdb(const fs::path& path) {
  volume::ensure_openvdb();
  if (!fs::exists(path)) throw InputError(fmt::format("{}: no such file", path.string()));
  std::ostringstream os;
  try {
    openvdb::io::File in(path.string());
    in.open();
    os << path.string() << " (OpenVDB file format " << in.version() << ")\n";
    const auto meta = in.getMetadata();
    for (auto it = meta->beginMeta(); it != meta->endMeta(); ++it) {
      std::string value = it->second->str();
      for (auto& c : value)
        if (c == '\n') c = ',';
      os << "  meta " << it->first << " = " << value << "\n";
    }
    for (auto nameIter = in.beginName(); nameIter != in.endName(); ++nameIter) {
      openvdb::GridBase::Ptr grid = in.readGrid(nameIter.gridName());
      const auto bbox = grid->evalActiveVoxelBoundingBox();
      const auto& xf = grid->transform();
      const openvdb::Vec3d vs = xf.voxelSize();
      const openvdb::Vec3d o = xf.indexToWorld(openvdb::Vec3d(0, 0, 0));
      os << "  grid '" << grid->getName() << "' " << grid->valueType() << " class "
         << openvdb::GridBase::gridClassToString(grid->getGridClass()) << ": " << grid->activeVoxelCount()
         << " active voxels, index bbox " << bbox.min() << " .. " << bbox.max() << ", voxel " << vs[0]
         << " m, voxel (0,0,0) centre at " << o << ", " << grid->memUsage() / 1024 << " KiB in memory\n";
    }
    in.close();
  } catch (const openvdb::Exception& e) {
    throw InputError(fmt::format("{}: not a readable OpenVDB file: {}", path.string(), e.what()));
  }
  return os.str();
}

}  // namespace wg::io
