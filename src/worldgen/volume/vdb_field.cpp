#include <worldgen/volume/vdb_field.h>

#include <openvdb/tools/Interpolation.h>

#include <worldgen/core/error.h>
#include <worldgen/core/message.h>
#include <worldgen/volume/grids_impl.h>

namespace wg::volume {

namespace {

class VdbField final : public model::Field {
 public:
  VdbField(openvdb::FloatGrid::Ptr grid, const VdbFieldParams& p) : m_grid(std::move(grid)), m_p(p) {
    const openvdb::CoordBBox ib = m_grid->evalActiveVoxelBoundingBox();
    // world bounds of the active voxels (their extent, half a voxel past the centres)
    const openvdb::Vec3d lo = m_grid->transform().indexToWorld(ib.min().asVec3d() - openvdb::Vec3d(0.5));
    const openvdb::Vec3d hi = m_grid->transform().indexToWorld(ib.max().asVec3d() + openvdb::Vec3d(0.5));
    m_src = {{std::min(lo.x(), hi.x()), std::min(lo.y(), hi.y()), std::min(lo.z(), hi.z())},
             {std::max(lo.x(), hi.x()), std::max(lo.y(), hi.y()), std::max(lo.z(), hi.z())}};
    m_empty = ib.empty();
  }

  model::BlockClass classify(const Box3d& box, model::VoxelSample&) const override {
    if (m_empty) return model::BlockClass::Empty;
    const Box3d src_box = m_p.fit ? Box3d{to_source(box.lo), to_source(box.hi)} : box;
    const Vec3d pad(m_grid->voxelSize()[0]);
    const Box3d grown{m_src.lo - pad, m_src.hi + pad};
    return grown.overlaps(src_box) ? model::BlockClass::Mixed : model::BlockClass::Empty;
  }

  void sample_block(const model::Block& b, model::VoxelSample* out) const override {
    const auto acc = m_grid->getConstAccessor();
    const auto& xf = m_grid->transform();
    for (int i = 0; i < model::kBlockDim; ++i)
      for (int j = 0; j < model::kBlockDim; ++j)
        for (int k = 0; k < model::kBlockDim; ++k) {
          const Vec3d w = to_source(b.first + Vec3d(i, j, k) * b.voxel);
          const openvdb::Vec3d ip = xf.worldToIndex(openvdb::Vec3d(w.x, w.y, w.z));
          const float v = openvdb::tools::BoxSampler::sample(acc, ip) * float(m_p.scale);
          out[model::block_index(i, j, k)] = v > 0.0f ? model::VoxelSample{v, int32_t(m_p.type), m_p.material} : model::VoxelSample{};
        }
  }

 private:
  Vec3d to_source(const Vec3d& p) const {
    if (!m_p.fit) return p;
    const Box3d& f = *m_p.fit;
    return m_src.lo + (p - f.lo) / f.extent() * m_src.extent();
  }

  openvdb::FloatGrid::Ptr m_grid;
  VdbFieldParams m_p;
  Box3d m_src;
  bool m_empty = true;
};

}  // namespace

namespace {

openvdb::FloatGrid::Ptr read_float_grid(const std::filesystem::path& path, const std::string& name, uint64_t budget) {
  const std::string f = path.string();
  const UntrustedVdb file = read_untrusted_vdb(path, &name, budget);
  if (file.grids.empty()) throw InputError(fmt::format("{}: no grid named '{}'", f, quote(name)));
  const openvdb::GridBase::Ptr base = file.grids.front();
  auto grid = openvdb::gridPtrCast<openvdb::FloatGrid>(base);
  if (!grid) throw InputError(fmt::format("{}: grid '{}' holds {} values, expected float", f, name, base->valueType()));
  return grid;
}

}  // namespace

std::unique_ptr<model::Field> load_vdb_field(const VdbFieldParams& p) {
  if (!p.bricks.empty()) {
    // a bricked volume: each brick's grid read apart (a corrupt one named), its leaves moved
    // into the first's tree (OpenVDB's merge; the bricks' leaves are disjoint)
    openvdb::FloatGrid::Ptr merged;
    uint64_t used = 0;
    for (const auto& b : p.bricks) {
      const uint64_t left = p.memory_budget == 0 ? 0 : (used < p.memory_budget ? p.memory_budget - used : 1);
      openvdb::FloatGrid::Ptr g = read_float_grid(b, p.grid, left);
      used += g->memUsage();  // the brick's nodes move into the merged tree
      if (!merged) {
        merged = g;
      } else {
        if (g->transform() != merged->transform())
          throw InputError(fmt::format("{}: brick {} has another transform than {}: not one volume's bricks", p.file.string(),
                                       b.filename().string(), p.bricks.front().filename().string()));
        merged->tree().merge(g->tree());
      }
      if (p.memory_budget && used > p.memory_budget)
        throw BudgetError(fmt::format("{}: its bricks' '{}' grids need more than {:.1f} MiB in memory, above the budget", p.file.string(),
                                      p.grid, double(p.memory_budget) / 1048576.0));
    }
    return std::make_unique<VdbField>(merged, p);
  }
  return std::make_unique<VdbField>(read_float_grid(p.file, p.grid, p.memory_budget), p);
}

}  // namespace wg::volume
