// The generic baker: any model::Field → sparse OpenVDB grids over a lattice, in parallel,
// honouring the insertion priority (SPEC.md §1). Blocks are 8³ voxels, one OpenVDB leaf each.
#include <worldgen/volume/grids_impl.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <vector>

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

struct BlockGrid {
  Vec3i n;  // blocks per axis
  explicit BlockGrid(const Lattice& l)
      : n{(l.dims.x + kBlockDim - 1) / kBlockDim, (l.dims.y + kBlockDim - 1) / kBlockDim,
          (l.dims.z + kBlockDim - 1) / kBlockDim} {}
  size_t count() const { return size_t(n.x) * size_t(n.y) * size_t(n.z); }
  Vec3i coord(size_t b) const {
    const auto yz = size_t(n.y) * size_t(n.z);
    return {int32_t(b / yz), int32_t((b / size_t(n.z)) % size_t(n.y)), int32_t(b % size_t(n.z))};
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
constexpr uint64_t kIntLeafBytes = sizeof(openvdb::Int32Tree::LeafNodeType) + kBlockVoxels * sizeof(int32_t);
constexpr uint64_t kLeafTripleBytes = kFloatLeafBytes + 2 * kIntLeafBytes;
// InternalNode<Leaf, 4> (16³ children) and InternalNode<., 5> (32³), for three grids
constexpr uint64_t kLower = sizeof(openvdb::FloatTree::RootNodeType::ChildNodeType::ChildNodeType) +
                            2 * sizeof(openvdb::Int32Tree::RootNodeType::ChildNodeType::ChildNodeType);
constexpr uint64_t kUpper = sizeof(openvdb::FloatTree::RootNodeType::ChildNodeType) +
                            2 * sizeof(openvdb::Int32Tree::RootNodeType::ChildNodeType);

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
  e.bytes = e.mixed_blocks * kLeafTripleBytes + distinct(lower) * kLower + distinct(upper) * kUpper;
  return e;
}

// Occupancy of the earlier volumes, for the priority rule; one instance per worker chunk.
class PriorityMask {
 public:
  PriorityMask(std::span<const BakedVolume* const> earlier, const Box3d& bounds) {
    for (const BakedVolume* v : earlier)
      if (v->has_occupying() && v->lattice().bounds().overlaps(bounds))
        m_items.push_back({&v->lattice(), v->grids().type->getConstAccessor()});
  }
  bool empty() const { return m_items.empty(); }
  bool occupied(const Vec3d& p) {
    for (auto& it : m_items) {
      const Vec3i c = it.lattice->index_of(p);
      if (!it.lattice->inside(c)) continue;
      if (model::occupies(it.acc.getValue(openvdb::Coord(c.x, c.y, c.z)))) return true;
    }
    return false;
  }

 private:
  struct Item {
    const Lattice* lattice;
    openvdb::Int32Grid::ConstAccessor acc;
  };
  std::vector<Item> m_items;
};

struct BlockResult {
  enum Kind : uint8_t { None, Tile, Leaves } kind = None;
  VoxelSample tile{};
  std::unique_ptr<openvdb::FloatTree::LeafNodeType> density;
  std::unique_ptr<openvdb::Int32Tree::LeafNodeType> type, material;
};

}  // namespace

MemoryEstimate estimate_memory(const model::Field& field, const Lattice& lattice) {
  const BlockGrid bg(lattice);
  return estimate_from(classify_all(field, lattice, bg), bg);
}

std::unique_ptr<BakedVolume> bake(const model::Field& field, const Lattice& l,
                                  std::span<const BakedVolume* const> earlier, const BakeOptions& options) {
  ensure_openvdb();
  const auto t0 = std::chrono::steady_clock::now();
  const BlockGrid bg(l);
  const Classified cls = classify_all(field, l, bg);

  // the blocks that need work, in block order
  std::vector<size_t> todo;
  for (size_t b = 0; b < bg.count(); ++b)
    if (cls.cls[b] != uint8_t(BlockClass::Empty)) todo.push_back(b);
  std::vector<BlockResult> results(todo.size());

  std::atomic<size_t> done{0};
  std::atomic<bool> stop{false};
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
    for (size_t t = t0_; t < t1_; ++t) {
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
        continue;
      }

      // leaves for the three grids
      const openvdb::Coord origin(bc.x * kBlockDim, bc.y * kBlockDim, bc.z * kBlockDim);
      r.kind = BlockResult::Leaves;
      r.density = std::make_unique<openvdb::FloatTree::LeafNodeType>(origin, 0.0f, false);
      r.type = std::make_unique<openvdb::Int32Tree::LeafNodeType>(origin, 0, false);
      r.material = std::make_unique<openvdb::Int32Tree::LeafNodeType>(origin, 0, false);
      for (openvdb::Index n = 0; n < openvdb::Index(kBlockVoxels); ++n) {
        const VoxelSample& s = buf[n];
        if (s.density <= 0.0f) continue;
        r.density->setValueOn(n, s.density);
        r.type->setValueOn(n, s.type);
        r.material->setValueOn(n, s.material);
      }
    }
    const size_t d = done.fetch_add(t1_ - t0_) + (t1_ - t0_);
    options.progress(stage, double(d) / double(todo.size()));
  });
  if (stop) throw Cancelled();

  // assemble the trees in block order (deterministic), then merge uniform tiles upward
  auto grids = std::make_shared<Grids>();
  grids->density = openvdb::FloatGrid::create(0.0f);
  grids->type = openvdb::Int32Grid::create(0);
  grids->material = openvdb::Int32Grid::create(0);
  auto& dt = grids->density->tree();
  auto& tt = grids->type->tree();
  auto& mt = grids->material->tree();
  bool occupying = false;
  BakeStats stats;
  for (size_t t = 0; t < todo.size(); ++t) {
    BlockResult& r = results[t];
    const Vec3i bc = bg.coord(todo[t]);
    const openvdb::Coord origin(bc.x * kBlockDim, bc.y * kBlockDim, bc.z * kBlockDim);
    if (r.kind == BlockResult::Tile) {
      dt.addTile(1, origin, r.tile.density, true);
      tt.addTile(1, origin, r.tile.type, true);
      mt.addTile(1, origin, r.tile.material, true);
      occupying = occupying || model::occupies(r.tile.type);
    } else if (r.kind == BlockResult::Leaves) {
      for (auto it = r.type->cbeginValueOn(); it; ++it) occupying = occupying || model::occupies(*it);
      dt.addLeaf(r.density.release());
      tt.addLeaf(r.type.release());
      mt.addLeaf(r.material.release());
      ++stats.leaf_nodes;
    }
  }
  results.clear();
  openvdb::tools::prune(dt, 0.0f, false);
  openvdb::tools::prune(tt, 0, false);
  openvdb::tools::prune(mt, 0, false);

  const auto xf = make_transform(l);
  for (openvdb::GridBase* g : std::initializer_list<openvdb::GridBase*>{grids->density.get(), grids->type.get(), grids->material.get()})
    g->setTransform(xf);
  grids->density->setName("density");
  grids->density->setGridClass(openvdb::GRID_FOG_VOLUME);
  grids->type->setName("type");
  grids->material->setName("material");

  stats.active_voxels = dt.activeVoxelCount();
  stats.memory_bytes = dt.memUsage() + tt.memUsage() + mt.memUsage();
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  options.progress(stage, 1.0);
  auto out = std::make_unique<BakedVolume>(options.name, l, std::move(grids), stats);
  return out;
}

// ---------------------------------------------------------------------------------------
BakedVolume::BakedVolume(std::string name, const Lattice& lattice, std::shared_ptr<Grids> grids, const BakeStats& stats)
    : m_name(std::move(name)), m_lattice(lattice), m_grids(std::move(grids)), m_stats(stats) {
  for (auto it = m_grids->type->cbeginValueOn(); it; ++it)
    if (model::occupies(*it)) {
      m_has_occupying = true;
      break;
    }
}

BakedVolume::~BakedVolume() = default;

model::VoxelSample BakedVolume::at_index(const Vec3i& c) const {
  const openvdb::Coord ijk(c.x, c.y, c.z);
  const auto dacc = m_grids->density->getConstAccessor();
  if (!dacc.isValueOn(ijk)) return {};
  return {dacc.getValue(ijk), m_grids->type->getConstAccessor().getValue(ijk),
          m_grids->material->getConstAccessor().getValue(ijk)};
}

void BakedVolume::dense(const Vec3i& lo, const Vec3i& dims, float* density, int32_t* type, int32_t* material) const {
  const size_t sx = size_t(dims.x), sxy = size_t(dims.x) * size_t(dims.y);
  parallel_for(size_t(dims.z), 1, [&](size_t k0, size_t k1) {
    const auto dacc = m_grids->density->getConstAccessor();
    const auto tacc = m_grids->type->getConstAccessor();
    const auto macc = m_grids->material->getConstAccessor();
    for (size_t k = k0; k < k1; ++k)
      for (int j = 0; j < dims.y; ++j)
        for (int i = 0; i < dims.x; ++i) {
          const openvdb::Coord ijk(lo.x + i, lo.y + j, lo.z + int(k));
          const size_t n = k * sxy + size_t(j) * sx + size_t(i);
          const bool on = dacc.isValueOn(ijk);
          if (density) density[n] = on ? dacc.getValue(ijk) : 0.0f;
          if (type) type[n] = on ? tacc.getValue(ijk) : 0;
          if (material) material[n] = on ? macc.getValue(ijk) : 0;
        }
  });
}

void BakedVolume::for_each_active(const std::function<void(const Vec3i&, const model::VoxelSample&)>& fn) const {
  const auto tacc = m_grids->type->getConstAccessor();
  const auto macc = m_grids->material->getConstAccessor();
  for (auto it = m_grids->density->cbeginValueOn(); it; ++it) {
    openvdb::CoordBBox bb;
    it.getBoundingBox(bb);
    for (auto c = bb.begin(); c; ++c) {
      const openvdb::Coord ijk = *c;
      fn({ijk.x(), ijk.y(), ijk.z()}, {*it, tacc.getValue(ijk), macc.getValue(ijk)});
    }
  }
}

}  // namespace wg::volume
