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

std::unique_ptr<model::Field> load_vdb_field(const VdbFieldParams& p) {
  const std::string f = p.file.string();
  const UntrustedVdb file = read_untrusted_vdb(p.file, &p.grid, p.memory_budget);
  if (file.grids.empty()) throw InputError(fmt::format("{}: no grid named '{}'", f, quote(p.grid)));
  const openvdb::GridBase::Ptr base = file.grids.front();
  auto grid = openvdb::gridPtrCast<openvdb::FloatGrid>(base);
  if (!grid) throw InputError(fmt::format("{}: grid '{}' holds {} values, expected float", f, p.grid, base->valueType()));
  return std::make_unique<VdbField>(grid, p);
}

}  // namespace wg::volume
