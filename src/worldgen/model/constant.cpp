#include <worldgen/model/constant.h>

#include <algorithm>

#include <worldgen/core/param_error.h>

namespace wg::model {

void ConstantParams::validate() const { require_range("density", density, 0.0, 1e6); }

Constant::Constant(const ConstantParams& params)
    : m_sample{float(params.density), int32_t(params.type), params.material} {
  params.validate();
}

BlockClass Constant::classify(const Box3d&, VoxelSample& uniform) const {
  if (m_sample.density <= 0.0f) return BlockClass::Empty;
  uniform = m_sample;
  return BlockClass::Uniform;
}

void Constant::sample_block(const Block&, VoxelSample* out) const { std::fill(out, out + kBlockVoxels, m_sample); }

}  // namespace wg::model
