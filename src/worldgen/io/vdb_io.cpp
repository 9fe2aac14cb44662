#include <worldgen/io/vdb_io.h>

#include <bit>
#include <cstring>
#include <fstream>
#include <iterator>
#include <optional>
#include <sstream>

#include <cmath>

#include <nanovdb/util/IO.h>
#include <nanovdb/util/OpenToNanoVDB.h>
#include <openvdb/io/File.h>

#include <worldgen/core/atomic_file.h>
#include <worldgen/core/error.h>
#include <worldgen/core/message.h>
#include <worldgen/core/parallel.h>
#include <worldgen/core/rng.h>
#include <worldgen/volume/grids_impl.h>

namespace wg::io {

namespace fs = std::filesystem;

namespace {

// the file's UUID (header bytes 21–56) set from a 128-bit hash of everything else
void stamp_content_uuid(const fs::path& file);

// Writes the grids (Blosc, active masks) to a temporary beside `path`, lets `finish` touch it
// up, then renames it over `path`.
void write_grids(const fs::path& path, const openvdb::GridPtrVec& grids, const openvdb::MetaMap& meta,
                 void (*finish)(const fs::path&) = nullptr) {
  AtomicFile file(path);
  try {
    openvdb::io::File out(file.temp_path().string());
    out.setCompression(openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK);
    out.write(grids, meta);
    out.close();
  } catch (const openvdb::Exception& e) {
    throw std::runtime_error(fmt::format("{}: cannot write: {}", path.string(), e.what()));
  }
  if (finish) finish(file.temp_path());
  file.commit();
}

// the grid's transform in the file's frame (export.h): z up turns the world +90° about x
openvdb::math::Transform::Ptr file_transform(const openvdb::math::Transform& xf, UpAxis up) {
  openvdb::math::Transform::Ptr t = xf.copy();
  if (up == UpAxis::Z) t->postRotate(M_PI / 2.0, openvdb::math::X_AXIS);
  return t;
}

// a grid sharing `g`'s tree with the file's transform
template <typename GridT>
typename GridT::Ptr in_file_frame(const typename GridT::Ptr& g, UpAxis up) {
  if (up == UpAxis::Y) return g;
  typename GridT::Ptr c = openvdb::gridPtrCast<GridT>(g->copyGrid());
  c->setTransform(file_transform(g->transform(), up));
  return c;
}

openvdb::Int32Grid::Ptr named(openvdb::Int32Grid::Ptr g, const char* name) {
  g->setName(name);
  return g;
}

std::string join(const std::vector<std::string>& v, char sep) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? std::string(1, sep) : std::string()) + v[i];
  return s;
}
}  // namespace

void write_vdb(const fs::path& path, const volume::BakedVolume& v, const VdbFileInfo& info) {
  volume::ensure_openvdb();
  const volume::Grids& g = v.grids();
  // the files keep int32 `type` and `material` grids: expanded from the codes for the write
  openvdb::GridPtrVec grids{in_file_frame<openvdb::FloatGrid>(g.density, info.up),
                            in_file_frame<openvdb::Int32Grid>(named(volume::expand(g, volume::ClassField::Type), "type"), info.up),
                            in_file_frame<openvdb::Int32Grid>(named(volume::expand(g, volume::ClassField::Material), "material"), info.up)};
  openvdb::MetaMap meta;
  meta.insertMeta("worldgen:volume", openvdb::StringMetadata(v.name()));
  meta.insertMeta("worldgen:materials", openvdb::StringMetadata(join(info.materials, '\n')));
  std::vector<std::string> types;
  for (int t = 0; t < model::kElementTypeCount; ++t) types.emplace_back(model::element_type_name(model::ElementType(t)));
  meta.insertMeta("worldgen:types", openvdb::StringMetadata(join(types, '\n')));
  for (const auto& [k, val] : info.extra) meta.insertMeta("worldgen:" + k, openvdb::StringMetadata(val));
  meta.insertMeta("worldgen:up_axis", openvdb::StringMetadata(info.up == UpAxis::Z ? "z" : "y"));
  // the file's UUID from its content: the same volume gives the same bytes, on any machine
  write_grids(path, grids, meta, stamp_content_uuid);
}

void write_nvdb(const fs::path& path, const volume::BakedVolume& v, UpAxis up) {
  volume::ensure_openvdb();
  const volume::Grids& g = v.grids();
  std::vector<nanovdb::GridHandle<nanovdb::HostBuffer>> handles;
  handles.push_back(nanovdb::openToNanoVDB(*in_file_frame<openvdb::FloatGrid>(g.density, up)));
  handles.push_back(nanovdb::openToNanoVDB(*in_file_frame<openvdb::Int32Grid>(named(volume::expand(g, volume::ClassField::Type), "type"), up)));
  handles.push_back(
      nanovdb::openToNanoVDB(*in_file_frame<openvdb::Int32Grid>(named(volume::expand(g, volume::ClassField::Material), "material"), up)));
  AtomicFile file(path);
  try {
    nanovdb::io::writeGrids(file.temp_path().string(), handles);
  } catch (const std::exception& e) {
    throw std::runtime_error(fmt::format("{}: cannot write: {}", path.string(), e.what()));
  }
  file.commit();
}

namespace {

// OpenVDB's file header: magic (8 bytes), file version (4), library version (4 + 4), whether
// grid offsets follow (1), then the UUID as 36 ASCII characters.
constexpr size_t kUuidOffset = 21, kUuidLength = 36;

void stamp_content_uuid(const fs::path& file) {
  // 128 bits from two lanes of different bases over everything but the UUID: the header's 21
  // bytes by FNV-1a, then the rest as little-endian 64-bit words, each x = rotl((x ^ w) · p,
  // 27) with FNV's prime p (the rotation brings a word's high bits down, where the next
  // products spread them over the whole lane), a last partial word's bytes by FNV-1a. Eight
  // bytes a step rather than one: about 1.5 against 13 ms for a 250 m frame's 9 MB. The file
  // is read in pieces (a volume's file can be larger than what its grids took in memory).
  std::ifstream in(file, std::ios::binary);
  std::string head(kUuidOffset + kUuidLength, '\0');
  if (!in.read(head.data(), std::streamsize(head.size())) || head[kUuidOffset + 8] != '-')
    throw std::runtime_error(fmt::format("{}: unexpected OpenVDB header", file.string()));
  constexpr uint64_t kPrime = 0x100000001b3ull;
  uint64_t a = hash_tag(std::string_view(head).substr(0, kUuidOffset), 0xcbf29ce484222325ull);
  uint64_t b = hash_tag(std::string_view(head).substr(0, kUuidOffset), 0x84222325cbf29ce4ull);
  std::string chunk(size_t(1) << 20, '\0');  // a whole number of words: only the last piece has a tail
  while (in) {
    in.read(chunk.data(), std::streamsize(chunk.size()));
    const size_t n = size_t(in.gcount()), words = n / 8;
    for (size_t i = 0; i < words; ++i) {
      uint64_t w;
      std::memcpy(&w, chunk.data() + 8 * i, 8);  // little-endian (x86-64, AArch64)
      a = std::rotl((a ^ w) * kPrime, 27);
      b = std::rotl((b ^ w) * kPrime, 27);
    }
    for (size_t i = 8 * words; i < n; ++i) {
      a = (a ^ uint8_t(chunk[i])) * kPrime;
      b = (b ^ uint8_t(chunk[i])) * kPrime;
    }
  }
  const uint64_t h[2] = {a, b};
  in.close();
  const std::string hex = fmt::format("{:016x}{:016x}", h[0], h[1]);
  const std::string uuid = hex.substr(0, 8) + "-" + hex.substr(8, 4) + "-" + hex.substr(12, 4) + "-" + hex.substr(16, 4) + "-" + hex.substr(20, 12);
  std::fstream io(file, std::ios::binary | std::ios::in | std::ios::out);
  io.seekp(std::streamoff(kUuidOffset));
  io.write(uuid.data(), std::streamsize(uuid.size()));
  if (!io) throw std::runtime_error(fmt::format("{}: cannot write", file.string()));
}

template <typename GridT, typename Value>
typename GridT::Ptr dense_to_grid(const DenseLayout& l, const DenseGrid& d, Value background, Value make(const float*)) {
  auto grid = GridT::create(background);
  auto acc = grid->getAccessor();
  const size_t c = size_t(d.components);
  for (int k = 0; k < l.nz; ++k)
    for (int j = 0; j < l.ny; ++j)
      for (int i = 0; i < l.nx; ++i) {
        const float* v = d.values + ((size_t(k) * size_t(l.ny) + size_t(j)) * size_t(l.nx) + size_t(i)) * c;
        bool differs = d.all_active;
        for (size_t a = 0; a < c && !differs; ++a) differs = v[a] != (c == 1 ? d.background : 0.0f);
        if (differs) acc.setValue(openvdb::Coord(i, j, k), make(v));
      }
  return grid;
}

}  // namespace

struct DenseVdb::Impl {
  openvdb::GridPtrVec grids;
  openvdb::MetaMap meta;
};

DenseVdb::DenseVdb(const DenseLayout& l, const std::vector<DenseGrid>& grids, const std::map<std::string, std::string>& meta)
    : m(std::make_unique<Impl>()) {
  volume::ensure_openvdb();
  auto lin = openvdb::math::Transform::createLinearTransform(l.voxel);
  lin->postTranslate(openvdb::Vec3d(l.origin.x + 0.5 * l.voxel, l.origin.y + 0.5 * l.voxel, l.origin.z + 0.5 * l.voxel));
  const auto xf = file_transform(*lin, l.up);
  // each grid by one thread, the same tree whichever
  m->grids.resize(grids.size());
  parallel_for(grids.size(), 1, [&](size_t g0, size_t g1) {
    for (size_t i = g0; i < g1; ++i) {
      const DenseGrid& d = grids[i];
      openvdb::GridBase::Ptr g;
      if (d.components == 1) {
        g = dense_to_grid<openvdb::FloatGrid, float>(l, d, d.background, [](const float* v) { return *v; });
      } else {
        auto vg = dense_to_grid<openvdb::Vec3SGrid, openvdb::Vec3s>(l, d, openvdb::Vec3s(0.0f),
                                                                [](const float* v) { return openvdb::Vec3s(v[0], v[1], v[2]); });
        vg->setVectorType(openvdb::VEC_CONTRAVARIANT_RELATIVE);
        g = vg;
      }
      g->setName(d.name);
      g->setTransform(xf);
      g->setGridClass(d.fog ? openvdb::GRID_FOG_VOLUME : openvdb::GRID_UNKNOWN);
      for (const auto& [k, v] : d.meta) g->insertMeta(k, openvdb::StringMetadata(v));
      m->grids[i] = g;
    }
  });
  for (const auto& [k, v] : meta) m->meta.insertMeta(k, openvdb::StringMetadata(v));
  m->meta.insertMeta("worldgen:up_axis", openvdb::StringMetadata(l.up == UpAxis::Z ? "z" : "y"));
}

DenseVdb::~DenseVdb() = default;

void DenseVdb::write(const fs::path& path) const { write_grids(path, m->grids, m->meta, stamp_content_uuid); }

std::string describe_vdb(const fs::path& path) {
  // a file to describe is anyone's: read in a child process, 4 GiB at most in memory
  const volume::UntrustedVdb file = volume::read_untrusted_vdb(path, nullptr, uint64_t(4) << 30);
  std::ostringstream os;
  {
    os << path.string() << " (OpenVDB file format " << file.version << ")\n";
    const auto& meta = file.meta;
    for (auto it = meta->beginMeta(); it != meta->endMeta(); ++it) {
      std::string value = it->second->str();
      for (auto& c : value)
        if (c == '\n') c = ',';
      os << "  meta " << quote(it->first, 100) << " = " << quote(value) << "\n";
    }
    for (const openvdb::GridBase::Ptr& grid : file.grids) {
      const auto bbox = grid->evalActiveVoxelBoundingBox();
      const auto& xf = grid->transform();
      const openvdb::Vec3d vs = xf.voxelSize();
      const openvdb::Vec3d o = xf.indexToWorld(openvdb::Vec3d(0, 0, 0));
      os << "  grid '" << quote(grid->getName(), 100) << "' " << grid->valueType() << " class "
         << openvdb::GridBase::gridClassToString(grid->getGridClass()) << ": " << grid->activeVoxelCount()
         << " active voxels, index bbox " << bbox.min() << " .. " << bbox.max() << ", voxel " << vs[0]
         << " m, voxel (0,0,0) centre at " << o << ", " << grid->memUsage() / 1024 << " KiB in memory\n";
    }
  }
  return os.str();
}

struct VdbVolumeFile::Impl {
  openvdb::FloatGrid::Ptr density;
  openvdb::Int32Grid::Ptr type, material;
};

VdbVolumeFile::VdbVolumeFile(const fs::path& path, uint64_t budget) : m(std::make_unique<Impl>()) {
  const volume::UntrustedVdb file = volume::read_untrusted_vdb(path, nullptr, budget);
  for (const openvdb::GridBase::Ptr& g : file.grids) {
    if (g->getName() == "density") m->density = openvdb::gridPtrCast<openvdb::FloatGrid>(g);
    if (g->getName() == "type") m->type = openvdb::gridPtrCast<openvdb::Int32Grid>(g);
    if (g->getName() == "material") m->material = openvdb::gridPtrCast<openvdb::Int32Grid>(g);
  }
  if (!m->density) throw InputError(fmt::format("{}: no float grid named 'density'", path.string()));
  const auto same = [&](const openvdb::GridBase::Ptr& g) { return !g || g->transform() == m->density->transform(); };
  if (!same(m->type) || !same(m->material))
    throw InputError(fmt::format("{}: the 'type' and 'material' grids' transforms differ from the density's", path.string()));
}

VdbVolumeFile::~VdbVolumeFile() = default;

void VdbVolumeFile::active_box(Vec3i& lo, Vec3i& hi) const {
  const openvdb::CoordBBox b = m->density->evalActiveVoxelBoundingBox();
  if (b.empty()) {
    lo = hi = Vec3i(0);
    return;
  }
  lo = {b.min().x(), b.min().y(), b.min().z()};
  hi = Vec3i(b.max().x(), b.max().y(), b.max().z()) + Vec3i(1);
}

double VdbVolumeFile::voxel_size() const { return m->density->voxelSize()[0]; }

Vec3d VdbVolumeFile::index_origin() const {
  const openvdb::Vec3d o = m->density->transform().indexToWorld(openvdb::Vec3d(0, 0, 0));
  return {o.x(), o.y(), o.z()};
}

uint64_t VdbVolumeFile::active_voxels() const { return m->density->activeVoxelCount(); }

void VdbVolumeFile::dense(const Vec3i& lo, const Vec3i& dims, const Vec3i& out_lo, const Vec3i& out_dims, float* density, int32_t* type,
                          int32_t* material) const {
  const Vec3i end = lo + dims, out_end = out_lo + out_dims;
  WG_CHECK(lo.x >= out_lo.x && lo.y >= out_lo.y && lo.z >= out_lo.z && end.x <= out_end.x && end.y <= out_end.y && end.z <= out_end.z);
  const auto d = m->density->getConstAccessor();
  std::optional<openvdb::Int32Grid::ConstAccessor> t, mt;
  if (m->type) t.emplace(m->type->getConstAccessor());
  if (m->material) mt.emplace(m->material->getConstAccessor());
  const size_t sx = size_t(out_dims.x), sxy = sx * size_t(out_dims.y);
  for (int k = lo.z; k < end.z; ++k)
    for (int j = lo.y; j < end.y; ++j)
      for (int i = lo.x; i < end.x; ++i) {
        const openvdb::Coord ijk(i, j, k);
        const size_t n = size_t(k - out_lo.z) * sxy + size_t(j - out_lo.y) * sx + size_t(i - out_lo.x);
        const bool on = d.isValueOn(ijk);
        if (density) density[n] = on ? d.getValue(ijk) : 0.0f;
        if (type) type[n] = on && t ? t->getValue(ijk) : 0;
        if (material) material[n] = on && mt ? mt->getValue(ijk) : 0;
      }
}

}  // namespace wg::io
