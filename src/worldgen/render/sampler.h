// Random numbers for one camera sample. Every (pixel, sample index) pair has its own PCG32
// stream derived from the render seed, so an image does not depend on the thread count, on
// the tile order or on how the samples are grouped into progressive passes.
#pragma once

#include <cstdint>

#include <worldgen/core/rng.h>

namespace wg::render {

class Sampler {
 public:
  /// @brief The stream of sample `index` of pixel `pixel` (row-major index) for `seed`.
  Sampler(uint64_t seed, uint64_t pixel, uint64_t index) : m_rng(derive_seed(seed, pixel), index) {}
  /// @brief Uniform in [0, 1).
  float get1d() { return m_rng.next_float(); }
  /// @brief A fresh seed for a child stream (e.g. a shadow ray's Russian roulette).
  uint64_t get_seed() { return (uint64_t(m_rng.next_u32()) << 32) | m_rng.next_u32(); }

 private:
  Pcg32 m_rng;
};

}  // namespace wg::render
