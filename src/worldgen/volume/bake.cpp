// The generic baker: any model::Field → sparse OpenVDB grids over a lattice, in parallel,
// honouring the insertion priority (SPEC.md §1). Blocks are 8³ voxels, one OpenVDB leaf each;
// a voxel's type and material are one 16-bit code into the volume's table of classes
// (docs/decisions.md 60).
#include <worldgen/volume/grids_impl.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <mutex>
#include <optional>
#include <vector>

#include <fmt/format.h>
#include <openvdb/tools/Prune.h>

#include <worldgen/core/error.h>
#include <worldgen/core/parallel.h>

namespace wg::volume {

using model::BlockClass;
using model::kBlockDim;
using model::kBlockVoxels;
using model::VoxelSample;

void ensure_openvdb() {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
}

openvdb::math::Transform::Ptr make_transform(const Lattice& l) {
  auto xf = openvdb::math::Transform::createLinearTransform(l.voxel);
  const Vec3d c = l.origin + Vec3d(0.5 * l.voxel);
  xf->postTranslate(openvdb::Vec3d(c.x, c.y, c.z));
  return xf;
}

Lattice Lattice::fit(const Box3d& box, double voxel) {
  WG_CHECK(voxel > 0 && !box.empty());
  const Vec3d n = box.extent() / voxel;
  const auto cells = [](double v) { return int32_t(std::max(1.0, std::ceil(v - 1e-6))); };
  return {box.lo, voxel, {cells(n.x), cells(n.y), cells(n.z)}};
}

Vec3i Lattice::index_of(const Vec3d& p) const {
  const Vec3d q = (p - origin) / voxel;
  return {int32_t(std::floor(q.x)), int32_t(std::floor(q.y)), int32_t(std::floor(q.z))};
}

namespace {

// The blocks of a lattice to bake: all of them, or a brick's (a box of them, clipped to the
// lattice); b counts them x major, the coordinates are the lattice's own.
struct BlockGrid {
  Vec3i lo{0, 0, 0};  // first block
  Vec3i n;            // blocks per axis
  BlockGrid(const Lattice& l, const std::optional<BlockRange>& range) : n(block_counts(l)) {
    if (!range) return;
    lo = max(range->lo, Vec3i(0));
    n = max(min(range->hi, n) - lo, Vec3i(0));
  }
  size_t count() const { return size_t(n.x) * size_t(n.y) * size_t(n.z); }
  Vec3i coord(size_t b) const {
    const auto yz = size_t(n.y) * size_t(n.z);
    return lo + Vec3i{int32_t(b / yz), int32_t((b / size_t(n.z)) % size_t(n.y)), int32_t(b % size_t(n.z))};
  }
};

model::Block block_at(const Lattice& l, const Vec3i& bc) {
  return {l.center(bc.x * kBlockDim, bc.y * kBlockDim, bc.z * kBlockDim), l.voxel};
}

// world box over the voxel centres of a block, clipped to the lattice, padded by half a voxel
Box3d block_box(const Lattice& l, const Vec3i& bc) {
  const Vec3i lo = bc * kBlockDim;
  const Vec3i hi = min(lo + Vec3i(kBlockDim), l.dims);
  return {l.origin + Vec3d(lo) * l.voxel, l.origin + Vec3d(hi) * l.voxel};
}

bool block_is_whole(const Lattice& l, const Vec3i& bc) {
  const Vec3i hi = (bc + Vec3i(1)) * kBlockDim;
  return hi.x <= l.dims.x && hi.y <= l.dims.y && hi.z <= l.dims.z;
}

// a leaf's value buffer lives on the heap, beside the node
constexpr uint64_t kFloatLeafBytes = sizeof(openvdb::FloatTree::LeafNodeType) + kBlockVoxels * sizeof(float);
constexpr uint64_t kCodeLeafBytes = sizeof(CodeTree::LeafNodeType) + kBlockVoxels * sizeof(int16_t);
constexpr uint64_t kLeafPairBytes = kFloatLeafBytes + kCodeLeafBytes;
// InternalNode<Leaf, 4> (16³ children) and InternalNode<., 5> (32³), for the two grids
constexpr uint64_t kLower = sizeof(openvdb::FloatTree::RootNodeType::ChildNodeType::ChildNodeType) +
                            sizeof(CodeTree::RootNodeType::ChildNodeType::ChildNodeType);
constexpr uint64_t kUpper = sizeof(openvdb::FloatTree::RootNodeType::ChildNodeType) + sizeof(CodeTree::RootNodeType::ChildNodeType);

struct Classified {
  std::vector<uint8_t> cls;
  std::vector<VoxelSample> uniform;  // per block, meaningful where cls == Uniform
};

Classified classify_all(const model::Field& field, const Lattice& l, const BlockGrid& bg) {
  Classified c;
  c.cls.resize(bg.count());
  c.uniform.resize(bg.count());
  parallel_for(bg.count(), 256, [&](size_t b0, size_t b1) {
    for (size_t b = b0; b < b1; ++b) {
      const Vec3i bc = bg.coord(b);
      const Vec3i count = min(Vec3i(kBlockDim), l.dims - bc * kBlockDim);
      c.cls[b] = uint8_t(field.classify_block(block_at(l, bc), count, c.uniform[b]));
    }
  });
  return c;
}

MemoryEstimate estimate_from(const Classified& c, const BlockGrid& bg) {
  MemoryEstimate e;
  std::vector<uint64_t> lower, upper;
  for (size_t b = 0; b < c.cls.size(); ++b) {
    if (c.cls[b] == uint8_t(BlockClass::Empty)) continue;
    (c.cls[b] == uint8_t(BlockClass::Mixed) ? e.mixed_blocks : e.uniform_blocks)++;
    const Vec3i bc = bg.coord(b);
    const auto key = [](const Vec3i& v, int s) {
      return (uint64_t(uint32_t(v.x >> s)) << 42) | (uint64_t(uint32_t(v.y >> s) & 0x1fffff) << 21) | (uint32_t(v.z >> s) & 0x1fffff);
    };
    lower.push_back(key(bc, 4));  // 16 blocks per lower internal node
    upper.push_back(key(bc, 9));  // 32 × 16 blocks per upper internal node
  }
  const auto distinct = [](std::vector<uint64_t>& v) {
    std::sort(v.begin(), v.end());
    return uint64_t(std::unique(v.begin(), v.end()) - v.begin());
  };
  e.bytes = e.mixed_blocks * kLeafPairBytes + distinct(lower) * kLower + distinct(upper) * kUpper;
  return e;
}

// Occupancy of the earlier volumes, for the priority rule; one instance per worker chunk.
class PriorityMask {
 public:
  PriorityMask(std::span<const BakedVolume* const> earlier, const Box3d& bounds) {
    for (const BakedVolume* v : earlier)
      if (v->has_occupying() && v->lattice().bounds().overlaps(bounds))
        m_items.push_back({&v->lattice(), v->classes(), v->grids().code->getConstAccessor()});
  }
  bool empty() const { return m_items.empty(); }
  bool occupied(const Vec3d& p) {
    for (auto& it : m_items) {
      const Vec3i c = it.lattice->index_of(p);
      if (!it.lattice->inside(c)) continue;
      if (model::occupies(it.classes[size_t(it.acc.getValue(openvdb::Coord(c.x, c.y, c.z)))].type)) return true;
    }
    return false;
  }

 private:
  struct Item {
    const Lattice* lattice;
    std::span<const VoxelClass> classes;
    CodeGrid::ConstAccessor acc;
  };
  std::vector<Item> m_items;
};

struct BlockResult {
  enum Kind : uint8_t { None, Tile, Leaves } kind = None;
  VoxelSample tile{};
  int16_t tile_code = 0;
  std::unique_ptr<openvdb::FloatTree::LeafNodeType> density;
  std::unique_ptr<CodeTree::LeafNodeType> code;
};

VoxelClass class_of(const VoxelSample& s) { return {s.type, s.material}; }

// The classes of the stored voxels, each given a code from 1 as it is first met (by whichever
// thread); final() sorts them, so the codes a volume ends with depend only on which classes it
// holds. Code 0 is kept for voxels not stored (a stored voxel of class (0, 0) gets its own).
class ClassTable {
 public:
  /// @brief The provisional code of `c`; -1 once more than kMaxVoxelClasses − 1 were met.
  int16_t intern(const VoxelClass& c) {
    std::lock_guard lock(m_mutex);
    if (const auto it = m_codes.find(c); it != m_codes.end()) return it->second;
    if (m_codes.size() + 1 >= kMaxVoxelClasses) return -1;
    const auto code = int16_t(m_codes.size() + 1);
    m_codes.emplace(c, code);
    return code;
  }
  /// @brief The classes sorted (after code 0's) and, per provisional code, its final one.
  std::vector<VoxelClass> final(std::vector<int16_t>& remap) const {
    std::vector<VoxelClass> sorted(1);
    remap.assign(m_codes.size() + 1, 0);
    for (const auto& [c, code] : m_codes) {  // std::map: in order
      remap[size_t(code)] = int16_t(sorted.size());
      sorted.push_back(c);
    }
    return sorted;
  }

 private:
  std::mutex m_mutex;
  std::map<VoxelClass, int16_t> m_codes;
};

}  // namespace

Vec3i block_counts(const Lattice& l) {
  return {(l.dims.x + kBlockDim - 1) / kBlockDim, (l.dims.y + kBlockDim - 1) / kBlockDim, (l.dims.z + kBlockDim - 1) / kBlockDim};
}

MemoryEstimate estimate_memory(const model::Field& field, const Lattice& lattice, const std::optional<BlockRange>& blocks) {
  const BlockGrid bg(lattice, blocks);
  return estimate_from(classify_all(field, lattice, bg), bg);
}

std::unique_ptr<BakedVolume> bake(const model::Field& field, const Lattice& l,
                                  std::span<const BakedVolume* const> earlier, const BakeOptions& options) {
  ensure_openvdb();
  const auto t0 = std::chrono::steady_clock::now();
  const BlockGrid bg(l, options.blocks);
  const Classified cls = classify_all(field, l, bg);

  // the blocks that need work, in block order
  std::vector<size_t> todo;
  for (size_t b = 0; b < bg.count(); ++b)
    if (cls.cls[b] != uint8_t(BlockClass::Empty)) todo.push_back(b);
  std::vector<BlockResult> results(todo.size());
  ClassTable table;

  std::atomic<size_t> done{0};
  std::atomic<bool> stop{false}, too_many{false};
  const std::string stage = "bake " + options.name;
  options.progress(stage, 0.0);
  constexpr size_t kGrain = 16;
  parallel_for(todo.size(), kGrain, [&](size_t t0_, size_t t1_) {
    if (stop.load(std::memory_order_relaxed)) return;
    if (options.progress.should_stop()) {
      stop = true;
      return;
    }
    std::vector<VoxelSample> buf(kBlockVoxels);
    // the block's classes and their codes: most blocks hold one or two
    std::vector<std::pair<VoxelClass, int16_t>> local;
    const auto code_of = [&](const VoxelSample& s) {
      const VoxelClass c = class_of(s);
      for (const auto& [lc, code] : local)
        if (lc == c) return code;
      const int16_t code = table.intern(c);
      if (code < 0) too_many = true;
      local.emplace_back(c, code);
      return code;
    };
    for (size_t t = t0_; t < t1_; ++t) {
      local.clear();
      const size_t b = todo[t];
      const Vec3i bc = bg.coord(b);
      const Box3d bounds = block_box(l, bc);
      PriorityMask mask(earlier, bounds);
      const bool whole = block_is_whole(l, bc);
      BlockResult& r = results[t];

      // set up the block's samples
      if (cls.cls[b] == uint8_t(BlockClass::Uniform)) {
        if (whole && mask.empty()) {
          r.kind = BlockResult::Tile;
          r.tile = cls.uniform[b];
          r.tile_code = code_of(r.tile);
          continue;
        }
        std::fill(buf.begin(), buf.end(), cls.uniform[b]);
      } else {
        field.sample_block(block_at(l, bc), buf.data());
      }

      // clip to the lattice, apply the insertion priority, drop air
      const model::Block blk = block_at(l, bc);
      int active = 0;
      bool uniform = true;
      for (int i = 0; i < kBlockDim; ++i)
        for (int j = 0; j < kBlockDim; ++j)
          for (int k = 0; k < kBlockDim; ++k) {
            VoxelSample& s = buf[size_t(model::block_index(i, j, k))];
            if (s.density <= 0.0f || !std::isfinite(s.density)) {
              s = {};
            } else if (!whole && !l.inside(bc * kBlockDim + Vec3i(i, j, k))) {
              s = {};
            } else if (!mask.empty() && mask.occupied(blk.first + Vec3d(i, j, k) * blk.voxel)) {
              s = {};
            } else {
              ++active;
            }
            uniform = uniform && s == buf[0];
          }
      if (active == 0) continue;
      if (uniform && active == kBlockVoxels) {
        r.kind = BlockResult::Tile;
        r.tile = buf[0];
        r.tile_code = code_of(r.tile);
        continue;
      }

      // leaves for the two grids
      const openvdb::Coord origin(bc.x * kBlockDim, bc.y * kBlockDim, bc.z * kBlockDim);
      r.kind = BlockResult::Leaves;
      r.density = std::make_unique<openvdb::FloatTree::LeafNodeType>(origin, 0.0f, false);
      r.code = std::make_unique<CodeTree::LeafNodeType>(origin, int16_t(0), false);
      for (openvdb::Index n = 0; n < openvdb::Index(kBlockVoxels); ++n) {
        const VoxelSample& s = buf[n];
        if (s.density <= 0.0f) continue;
        r.density->setValueOn(n, s.density);
        r.code->setValueOn(n, code_of(s));
      }
    }
    const size_t d = done.fetch_add(t1_ - t0_) + (t1_ - t0_);
    options.progress(stage, double(d) / double(todo.size()));
  });
  if (stop) throw Cancelled();
  if (too_many)
    throw InputError(fmt::format("volume '{}': its voxels hold more than {} distinct (type, material) pairs, the most a volume can",
                                 options.name, kMaxVoxelClasses));

  // the final codes: the classes in sorted order
  auto grids = std::make_shared<Grids>();
  std::vector<int16_t> remap;
  grids->classes = table.final(remap);
  parallel_for(results.size(), 64, [&](size_t t0_, size_t t1_) {
    for (size_t t = t0_; t < t1_; ++t) {
      BlockResult& r = results[t];
      r.tile_code = remap[size_t(r.tile_code)];
      if (r.kind != BlockResult::Leaves) continue;
      int16_t* v = r.code->buffer().data();
      for (int n = 0; n < kBlockVoxels; ++n) v[n] = remap[size_t(v[n])];
    }
  });

  // assemble the trees in block order (deterministic), then merge uniform tiles upward
  grids->density = openvdb::FloatGrid::create(0.0f);
  grids->code = CodeGrid::create(int16_t(0));
  auto& dt = grids->density->tree();
  auto& ct = grids->code->tree();
  BakeStats stats;
  for (size_t t = 0; t < todo.size(); ++t) {
    BlockResult& r = results[t];
    const Vec3i bc = bg.coord(todo[t]);
    const openvdb::Coord origin(bc.x * kBlockDim, bc.y * kBlockDim, bc.z * kBlockDim);
    if (r.kind == BlockResult::Tile) {
      dt.addTile(1, origin, r.tile.density, true);
      ct.addTile(1, origin, r.tile_code, true);
    } else if (r.kind == BlockResult::Leaves) {
      dt.addLeaf(r.density.release());
      ct.addLeaf(r.code.release());
      ++stats.leaf_nodes;
    }
  }
  results.clear();
  openvdb::tools::prune(dt, 0.0f, false);
  openvdb::tools::prune(ct, int16_t(0), false);

  const auto xf = make_transform(l);
  grids->density->setTransform(xf);
  grids->code->setTransform(xf);
  grids->density->setName("density");
  grids->density->setGridClass(openvdb::GRID_FOG_VOLUME);
  grids->code->setName("code");

  stats.active_voxels = dt.activeVoxelCount();
  stats.memory_bytes = dt.memUsage() + ct.memUsage();
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  options.progress(stage, 1.0);
  auto out = std::make_unique<BakedVolume>(options.name, l, std::move(grids), stats);
  return out;
}

// ---------------------------------------------------------------------------------------
BakedVolume::BakedVolume(std::string name, const Lattice& lattice, std::shared_ptr<Grids> grids, const BakeStats& stats)
    : m_name(std::move(name)), m_lattice(lattice), m_grids(std::move(grids)), m_stats(stats) {
  // every class but code 0's is held by some stored voxel
  for (size_t c = 1; c < m_grids->classes.size(); ++c) m_has_occupying = m_has_occupying || model::occupies(m_grids->classes[c].type);
}

BakedVolume::~BakedVolume() = default;

std::span<const VoxelClass> BakedVolume::classes() const { return m_grids->classes; }

model::VoxelSample BakedVolume::at_index(const Vec3i& c) const {
  const openvdb::Coord ijk(c.x, c.y, c.z);
  const auto dacc = m_grids->density->getConstAccessor();
  if (!dacc.isValueOn(ijk)) return {};
  const VoxelClass& k = m_grids->classes[size_t(m_grids->code->getConstAccessor().getValue(ijk))];
  return {dacc.getValue(ijk), k.type, k.material};
}

void BakedVolume::dense(const Vec3i& lo, const Vec3i& dims, float* density, int32_t* type, int32_t* material) const {
  const size_t sx = size_t(dims.x), sxy = size_t(dims.x) * size_t(dims.y);
  parallel_for(size_t(dims.z), 1, [&](size_t k0, size_t k1) {
    const auto dacc = m_grids->density->getConstAccessor();
    const auto cacc = m_grids->code->getConstAccessor();
    const std::vector<VoxelClass>& classes = m_grids->classes;
    for (size_t k = k0; k < k1; ++k)
      for (int j = 0; j < dims.y; ++j)
        for (int i = 0; i < dims.x; ++i) {
          const openvdb::Coord ijk(lo.x + i, lo.y + j, lo.z + int(k));
          const size_t n = k * sxy + size_t(j) * sx + size_t(i);
          const bool on = dacc.isValueOn(ijk);
          const VoxelClass& c = on ? classes[size_t(cacc.getValue(ijk))] : classes[0];
          if (density) density[n] = on ? dacc.getValue(ijk) : 0.0f;
          if (type) type[n] = c.type;
          if (material) material[n] = c.material;
        }
  });
}

void BakedVolume::for_each_active(const std::function<void(const Vec3i&, const model::VoxelSample&)>& fn) const {
  const auto cacc = m_grids->code->getConstAccessor();
  for (auto it = m_grids->density->cbeginValueOn(); it; ++it) {
    openvdb::CoordBBox bb;
    it.getBoundingBox(bb);
    for (auto c = bb.begin(); c; ++c) {
      const openvdb::Coord ijk = *c;
      const VoxelClass& k = m_grids->classes[size_t(cacc.getValue(ijk))];
      fn({ijk.x(), ijk.y(), ijk.z()}, {*it, k.type, k.material});
    }
  }
}

openvdb::Int32Grid::Ptr expand(const Grids& g, ClassField field) {
  std::vector<int32_t> lut(g.classes.size());
  for (size_t c = 0; c < lut.size(); ++c) lut[c] = field == ClassField::Type ? g.classes[c].type : g.classes[c].material;
  // the code tree's leaves as int32 leaves of their fields (in parallel: our loop), then its
  // tiles above the leaves, in order (OpenVDB's converting copy would run on oneTBB)
  using IntLeaf = openvdb::Int32Tree::LeafNodeType;
  std::vector<const CodeTree::LeafNodeType*> src;
  g.code->tree().getNodes(src);
  std::vector<std::unique_ptr<IntLeaf>> made(src.size());
  parallel_for(src.size(), 64, [&](size_t b, size_t e) {
    for (size_t n = b; n < e; ++n) {
      auto leaf = std::make_unique<IntLeaf>(src[n]->origin(), 0, false);
      leaf->setValueMask(src[n]->getValueMask());
      int32_t* v = leaf->buffer().data();
      const int16_t* c = src[n]->buffer().data();
      for (int i = 0; i < kBlockVoxels; ++i) v[i] = lut[size_t(c[i])];
      made[n] = std::move(leaf);
    }
  });
  auto tree = std::make_shared<openvdb::Int32Tree>(0);
  for (auto& leaf : made) tree->addLeaf(leaf.release());
  auto it = g.code->tree().cbeginValueAll();
  it.setMaxDepth(CodeTree::ValueAllCIter::LEAF_DEPTH - 1);  // tiles only
  for (; it; ++it)
    if (it.isValueOn() || *it != 0) tree->addTile(it.getLevel(), it.getCoord(), lut[size_t(*it)], it.isValueOn());
  openvdb::tools::prune(*tree, 0, false);
  auto out = openvdb::Int32Grid::create(tree);
  out->setTransform(g.code->transform().copy());
  return out;
}

}  // namespace wg::volume
