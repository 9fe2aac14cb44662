// A constant medium filling its box: fog, and the analytic test scenes (Beer–Lambert).
#pragma once

#include <worldgen/model/field.h>

namespace wg::model {

struct ConstantParams {
  double density = 1.0;                   ///< `density`, [0, 1e6]
  ElementType type = ElementType::Cloud;  ///< `type`, default a medium
  int32_t material = 0;
  void validate() const;
};

class Constant final : public Field {
 public:
  explicit Constant(const ConstantParams& params);
  BlockClass classify(const Box3d& box, VoxelSample& uniform) const override;
  void sample_block(const Block& block, VoxelSample* out) const override;

 private:
  VoxelSample m_sample;
};

}  // namespace wg::model
