// Bricked builds: the manifest (TOML, read with the scene's validating reader) and the brick
// baker that applies the insertion priority across bricked volumes (docs/decisions.md 61).
#include <worldgen/scene/bricks.h>

#include <algorithm>
#include <fstream>
#include <sstream>
#include <tuple>

#include <fmt/format.h>

#include <worldgen/core/error.h>
#include <worldgen/core/message.h>
#include <worldgen/io/vdb_io.h>
#include <worldgen/scene/build.h>
#include <worldgen/scene/toml_reader.h>

namespace wg::scene {

namespace fs = std::filesystem;

namespace {

constexpr uint64_t kMaxManifestBytes = uint64_t(64) << 20;  // 64 MiB: about a million bricks
constexpr int kMaxBricksPerAxis = 1 << 20;

// a TOML basic string ("…"), escaped by toml++
std::string toml_string(const std::string& s) {
  std::ostringstream os;
  os << toml::toml_formatter(toml::value<std::string>(s), toml::format_flags::allow_unicode_strings);
  return os.str();
}

std::string vec(const Vec3i& v) { return fmt::format("[{}, {}, {}]", v.x, v.y, v.z); }
std::string vec(const Vec3d& v) { return fmt::format("[{}, {}, {}]", v.x, v.y, v.z); }

Vec3i int_vec3(TomlReader& r, std::string_view key, int lo, int hi) {
  r.require(key, fmt::format("an array of three integers in [{}, {}]", lo, hi));
  const Vec3d v = r.vec3(key, Vec3d(0), double(lo), double(hi));
  if (v.x != std::floor(v.x) || v.y != std::floor(v.y) || v.z != std::floor(v.z))
    r.fail(key, fmt::format("must hold three integers, got [{}, {}, {}]", v.x, v.y, v.z));
  return {int(v.x), int(v.y), int(v.z)};
}

}  // namespace

Vec3i brick_counts(const volume::Lattice& lattice, int brick_blocks) {
  const Vec3i nb = volume::block_counts(lattice);
  return (nb + Vec3i(brick_blocks - 1)) / brick_blocks;
}

Vec3i BrickManifest::brick_counts() const { return scene::brick_counts(lattice, brick_blocks); }

BrickResult write_brick(const BrickBaker& baker, size_t v, const Vec3i& index, int brick_blocks, const io::VdbFileInfo& info,
                        bool nanovdb, const fs::path& dir, const Progress& progress) {
  const VolumeInstance& inst = baker.instance(v);
  const Vec3i nb = volume::block_counts(inst.lattice);
  const volume::BlockRange r{index * brick_blocks, min((index + Vec3i(1)) * brick_blocks, nb)};
  const auto brick = baker.bake(v, r, progress);
  const volume::BakeStats& st = brick->stats();
  BrickResult out;
  out.memory_bytes = st.memory_bytes;
  if (st.active_voxels == 0) return out;
  out.occupying = brick->has_occupying();
  const std::string stem = fmt::format("{}_{}_{}_{}", inst.desc->name, index.x, index.y, index.z);
  io::VdbFileInfo bi = info;
  bi.extra["brick"] = fmt::format("{},{},{}", index.x, index.y, index.z);
  bi.extra["brick_blocks"] = fmt::format("{},{},{} .. {},{},{}", r.lo.x, r.lo.y, r.lo.z, r.hi.x, r.hi.y, r.hi.z);
  io::write_vdb(dir / (stem + ".vdb"), *brick, bi);
  if (nanovdb) io::write_nvdb(dir / (stem + ".nvdb"), *brick, info.up);
  out.entry = BrickEntry{index, r, stem + ".vdb", st.active_voxels, st.leaf_nodes, uint64_t(fs::file_size(dir / (stem + ".vdb")))};
  return out;
}

BrickManifest make_manifest(const VolumeInstance& inst, const io::VdbFileInfo& info, int brick_blocks, std::vector<BrickEntry> entries) {
  BrickManifest m;
  m.volume = inst.desc->name;
  m.kind = inst.desc->kind;
  m.up_axis.assign(1, info.up == io::UpAxis::Z ? 'z' : 'y');  // (a char: GCC 12 warns falsely on assigning the literal)
  m.lattice = inst.lattice;
  m.brick_blocks = brick_blocks;
  std::sort(entries.begin(), entries.end(),
            [](const BrickEntry& a, const BrickEntry& b) { return std::tie(a.index.x, a.index.y, a.index.z) < std::tie(b.index.x, b.index.y, b.index.z); });
  for (const BrickEntry& e : entries) {
    m.active_voxels += e.active_voxels;
    m.leaf_nodes += e.leaf_nodes;
  }
  m.bricks = std::move(entries);
  return m;
}

std::string BrickManifest::to_toml() const {
  std::string s = fmt::format(
      "# worldgen bricked volume: the union of these .vdb files is the volume (docs/scale.md).\n"
      "# Every brick holds density (float), type and material (int32) in the volume's own index\n"
      "# space and transform; bricks not listed hold no voxels.\n"
      "format = \"worldgen-bricks\"\nversion = 1\nvolume = {}\nkind = {}\nup_axis = {}\n"
      "origin = {}        # the lattice's min corner, m (scene frame, y up)\nvoxel_size = {}\ndims = {}\n"
      "brick_blocks = {}  # 8³-voxel blocks on a side of a brick\nactive_voxels = {}\nleaf_nodes = {}\n",
      toml_string(volume), toml_string(kind), toml_string(up_axis), vec(lattice.origin), lattice.voxel, vec(lattice.dims),
      brick_blocks, active_voxels, leaf_nodes);
  for (const BrickEntry& b : bricks)
    s += fmt::format("\n[[brick]]\nindex = {}\nblocks_lo = {}\nblocks_hi = {}\nfile = {}\nactive_voxels = {}\nleaf_nodes = {}\nfile_bytes = {}\n",
                     vec(b.index), vec(b.blocks.lo), vec(b.blocks.hi), toml_string(b.file), b.active_voxels, b.leaf_nodes,
                     b.file_bytes);
  return s;
}

BrickManifest read_brick_manifest(const fs::path& path) {
  const std::string fname = path.string();
  std::error_code ec;
  const auto size = fs::file_size(path, ec);
  if (ec) throw InputError(fmt::format("{}: cannot open brick manifest", fname));
  if (size > kMaxManifestBytes)
    throw InputError(fmt::format("{}: a brick manifest of {} bytes: at most {} MiB", fname, size, kMaxManifestBytes >> 20));
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  toml::table root;
  try {
    root = toml::parse(ss.str(), fname);
  } catch (const toml::parse_error& e) {
    const auto& b = e.source().begin;
    throw InputError(fmt::format("{}:{}:{}: TOML syntax error: {}", fname, b.line, b.column, quote(e.description())));
  }
  TomlReader r(&root, "", fname);
  BrickManifest m;
  r.require("format", "\"worldgen-bricks\"");
  r.string("format", "worldgen-bricks", {"worldgen-bricks"});
  r.integer("version", 1, 1, 1);
  m.volume = r.required_string("volume");
  m.kind = r.string("kind", "");
  m.up_axis = r.string("up_axis", "y", {"y", "z"});
  m.lattice.origin = r.required_vec3("origin");
  r.require("voxel_size", "a positive number");
  m.lattice.voxel = r.number_positive("voxel_size", 1.0, 1e9, "m");
  m.lattice.dims = int_vec3(r, "dims", 1, 1 << 30);
  r.require("brick_blocks", "an integer in [1, 4096]");
  m.brick_blocks = int(r.integer("brick_blocks", kBrickBlocks, 1, 4096));
  m.active_voxels = uint64_t(r.integer("active_voxels", 0, 0, INT64_MAX));
  m.leaf_nodes = uint64_t(r.integer("leaf_nodes", 0, 0, INT64_MAX));
  const Vec3i counts = m.brick_counts();
  const Vec3i nb = volume::block_counts(m.lattice);
  uint64_t active = 0;
  for (TomlReader& b : r.tables("brick")) {
    BrickEntry e;
    e.index = int_vec3(b, "index", 0, kMaxBricksPerAxis);
    if (e.index.x >= counts.x || e.index.y >= counts.y || e.index.z >= counts.z)
      b.fail("index", fmt::format("brick {} outside the volume's {} bricks", vec(e.index), vec(counts)));
    e.blocks.lo = int_vec3(b, "blocks_lo", 0, 1 << 27);
    e.blocks.hi = int_vec3(b, "blocks_hi", 0, 1 << 27);
    // a brick covers exactly its cell of the grid of bricks, clipped to the lattice
    const volume::BlockRange want{e.index * m.brick_blocks, min((e.index + Vec3i(1)) * m.brick_blocks, nb)};
    if (e.blocks.lo != want.lo) b.fail("blocks_lo", fmt::format("must be {} for brick {}", vec(want.lo), vec(e.index)));
    if (e.blocks.hi != want.hi) b.fail("blocks_hi", fmt::format("must be {} for brick {}", vec(want.hi), vec(e.index)));
    e.file = b.required_string("file");
    if (e.file.empty() || e.file.find('/') != std::string::npos || e.file.find('\\') != std::string::npos || e.file[0] == '.')
      b.fail("file", fmt::format("must name a file in the manifest's folder, got \"{}\"", quote(e.file)));
    e.active_voxels = uint64_t(b.integer("active_voxels", 0, 0, INT64_MAX));
    e.leaf_nodes = uint64_t(b.integer("leaf_nodes", 0, 0, INT64_MAX));
    e.file_bytes = uint64_t(b.integer("file_bytes", 0, 0, INT64_MAX));
    b.finish();
    active += e.active_voxels;
    m.bricks.push_back(std::move(e));
  }
  for (size_t n = 1; n < m.bricks.size(); ++n) {
    const Vec3i a = m.bricks[n - 1].index, c = m.bricks[n].index;
    if (std::tie(a.x, a.y, a.z) >= std::tie(c.x, c.y, c.z))
      throw KeyError(fname, fmt::format("brick[{}].index", n), fmt::format("{} after {}: bricks are listed once each, x major", vec(c), vec(a)));
  }
  if (active != m.active_voxels)
    throw KeyError(fname, "active_voxels", fmt::format("{}, but the bricks hold {}", m.active_voxels, active));
  r.finish();
  return m;
}

std::string describe_bricks(const fs::path& path) {
  const BrickManifest m = read_brick_manifest(path);
  const Vec3i counts = m.brick_counts();
  uint64_t bytes = 0;
  std::string missing;
  for (const BrickEntry& b : m.bricks) {
    std::error_code ec;
    const auto size = fs::file_size(path.parent_path() / b.file, ec);
    if (ec) missing += fmt::format("\n  brick {}: {} is missing", vec(b.index), quote(b.file));
    else if (size != b.file_bytes) missing += fmt::format("\n  brick {}: {} has {} bytes, the manifest says {}", vec(b.index), quote(b.file), size, b.file_bytes);
    bytes += b.file_bytes;
  }
  if (!missing.empty()) throw InputError(fmt::format("{}: the bricked volume '{}' is incomplete:{}", path.string(), quote(m.volume), missing));
  const Vec3d hi = m.lattice.origin + Vec3d(m.lattice.dims) * m.lattice.voxel;
  std::string s = fmt::format(
      "{} (worldgen bricked volume '{}', {})\n  lattice {} × {} × {} voxels of {} m from {} to {} (y up; files {} up)\n"
      "  {} active voxels in {} leaves; {} of {} bricks ({} × {} × {}, {} voxels a side) hold voxels, {:.1f} MiB of .vdb\n",
      path.string(), quote(m.volume), quote(m.kind), m.lattice.dims.x, m.lattice.dims.y, m.lattice.dims.z, m.lattice.voxel,
      vec(m.lattice.origin), vec(hi), m.up_axis, m.active_voxels, m.leaf_nodes, m.bricks.size(),
      uint64_t(counts.x) * uint64_t(counts.y) * uint64_t(counts.z), counts.x, counts.y, counts.z, m.brick_blocks * 8,
      double(bytes) / double(1 << 20));
  for (const BrickEntry& b : m.bricks)
    s += fmt::format("  brick {} blocks {} .. {}: {} ({} active voxels, {} leaves)\n", vec(b.index), vec(b.blocks.lo), vec(b.blocks.hi),
                     quote(b.file), b.active_voxels, b.leaf_nodes);
  return s;
}

void read_bricks_dense(const fs::path& manifest, const Vec3i& lo, const Vec3i& dims, float* density, int32_t* type, int32_t* material,
                       uint64_t budget) {
  const BrickManifest m = read_brick_manifest(manifest);
  const size_t cells = size_t(dims.x) * size_t(dims.y) * size_t(dims.z);
  if (density) std::fill_n(density, cells, 0.0f);
  if (type) std::fill_n(type, cells, 0);
  if (material) std::fill_n(material, cells, 0);
  const Vec3i end = lo + dims;
  for (const BrickEntry& b : m.bricks) {
    const Vec3i a = max(b.blocks.lo * model::kBlockDim, lo), z = min(b.blocks.hi * model::kBlockDim, end);
    if (a.x >= z.x || a.y >= z.y || a.z >= z.z) continue;
    const io::VdbVolumeFile f(manifest.parent_path() / b.file, budget);
    f.dense(a, z - a, lo, dims, density, type, material);
  }
}

// ---------------------------------------------------------------------------------------

BrickBaker::BrickBaker(const std::vector<VolumeInstance>& instances) : m_instances(instances), m_occupying(instances.size(), -1) {}

void BrickBaker::finished(size_t v, bool occupying) { m_occupying[v] = occupying ? 1 : 0; }

const VolumeInstance& BrickBaker::instance(size_t v) const { return m_instances[v]; }

std::optional<volume::BlockRange> BrickBaker::cover(size_t v, const volume::BlockRange& r, size_t u) const {
  const volume::Lattice& lv = m_instances[v].lattice;
  const volume::Lattice& lu = m_instances[u].lattice;
  // the centres of v's voxels in r, and u's voxels containing them, one voxel more on each
  // side (the priority test's centres are computed block by block and may round across)
  const Vec3i first = r.lo * model::kBlockDim, last = min(r.hi * model::kBlockDim, lv.dims) - Vec3i(1);
  const Vec3i a = lu.index_of(lv.center(first.x, first.y, first.z)) - Vec3i(1);
  const Vec3i b = lu.index_of(lv.center(last.x, last.y, last.z)) + Vec3i(1);
  const Vec3i lo = max(a, Vec3i(0)), hi = min(b, lu.dims - Vec3i(1));
  if (lo.x > hi.x || lo.y > hi.y || lo.z > hi.z) return std::nullopt;
  return volume::BlockRange{lo / model::kBlockDim, hi / model::kBlockDim + Vec3i(1)};
}

std::unique_ptr<volume::BakedVolume> BrickBaker::bake(size_t v, const volume::BlockRange& blocks, const Progress& progress) const {
  // the parts of the earlier volumes this brick's priority test reads
  std::vector<std::unique_ptr<volume::BakedVolume>> parts;
  for (size_t u = 0; u < v; ++u) {
    WG_CHECK(m_occupying[u] >= 0);
    if (m_occupying[u] == 0) continue;
    if (!m_instances[u].lattice.bounds().overlaps(m_instances[v].lattice.bounds())) continue;
    if (const auto c = cover(v, blocks, u)) {
      auto part = bake(u, *c, {{}, progress.cancelled});
      if (part->has_occupying()) parts.push_back(std::move(part));
    }
  }
  std::vector<const volume::BakedVolume*> earlier;
  for (const auto& p : parts) earlier.push_back(p.get());
  volume::BakeOptions opt{m_instances[v].desc->name, progress};
  opt.blocks = blocks;
  return volume::bake(*m_instances[v].field, m_instances[v].lattice, earlier, opt);
}

int BrickBaker::brick_blocks_for(size_t v, uint64_t budget) const {
  int b = kBrickBlocks;
  while (b > 4 && brick_bytes_bound(v, b) > budget / 2) b /= 2;
  return b;
}

uint64_t BrickBaker::brick_bytes_bound(size_t v, int brick_blocks) const {
  // a brick's leaves: 6 bytes a voxel baked, 8 more while its int32 grids are written
  const uint64_t blocks = uint64_t(brick_blocks) * uint64_t(brick_blocks) * uint64_t(brick_blocks);
  const uint64_t leaf = uint64_t(model::kBlockVoxels) * 14 + 512;
  uint64_t bytes = blocks * leaf;
  // the earlier volumes' parts: at most the blocks that cover the brick's box (finer voxels cost more)
  const double side = double(brick_blocks * model::kBlockDim) * m_instances[v].lattice.voxel;
  for (size_t u = 0; u < v; ++u) {
    const double n = side / m_instances[u].lattice.voxel / model::kBlockDim + 3.0;
    bytes += uint64_t(n * n * n) * (uint64_t(model::kBlockVoxels) * 6 + 256);
  }
  return bytes;
}

}  // namespace wg::scene
