// Seeded randomness. Every random choice in World Generator derives from the scene's
// `world.seed` through `derive_seed` with a stream tag, so results never depend on the order
// or the thread in which things are computed.
#pragma once

#include <cstdint>
#include <string_view>

namespace wg {

/// @brief SplitMix64 finaliser: a bijective 64-bit mix (Steele et al. 2014).
constexpr uint64_t mix64(uint64_t z) {
  z += 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

/// @brief FNV-1a of a tag, for naming random streams ("cumulus.blobs", a volume's name);
/// `h` continues an earlier hash (FNV-1a of a + b = hash_tag(b, hash_tag(a))).
constexpr uint64_t hash_tag(std::string_view s, uint64_t h = 0xcbf29ce484222325ull) {
  for (char c : s) h = (h ^ uint8_t(c)) * 0x100000001b3ull;
  return h;
}

/// @brief A child seed for one named use of a parent seed.
constexpr uint64_t derive_seed(uint64_t seed, std::string_view tag) { return mix64(seed ^ mix64(hash_tag(tag))); }
constexpr uint64_t derive_seed(uint64_t seed, uint64_t index) { return mix64(seed ^ mix64(index + 0x632be59bd9b4e019ull)); }

/// @brief PCG32 (O'Neill 2014): small, fast, statistically good; one stream per seed.
class Pcg32 {
 public:
  explicit constexpr Pcg32(uint64_t seed, uint64_t stream = 0x14057b7ef767814full)
      : m_inc((stream << 1u) | 1u) {
    next_u32();
    m_state += seed;
    next_u32();
  }
  constexpr uint32_t next_u32() {
    uint64_t old = m_state;
    m_state = old * 6364136223846793005ull + m_inc;
    auto xorshifted = uint32_t(((old >> 18u) ^ old) >> 27u);
    auto rot = uint32_t(old >> 59u);
    return (xorshifted >> rot) | (xorshifted << ((-rot) & 31u));
  }
  /// @brief Uniform in [0, 1) with 24 bits (exactly representable floats).
  constexpr float next_float() { return float(next_u32() >> 8) * 0x1p-24f; }
  /// @brief Uniform in [0, 1) with 53 bits.
  constexpr double next_double() {
    uint64_t v = (uint64_t(next_u32()) << 21) ^ (uint64_t(next_u32()) >> 11);
    return double(v & ((1ull << 53) - 1)) * 0x1p-53;
  }
  /// @brief Uniform integer in [0, bound), unbiased (Lemire's method).
  constexpr uint32_t next_below(uint32_t bound) {
    uint64_t m = uint64_t(next_u32()) * bound;
    auto l = uint32_t(m);
    if (l < bound) {
      uint32_t t = (-bound) % bound;
      while (l < t) {
        m = uint64_t(next_u32()) * bound;
        l = uint32_t(m);
      }
    }
    return uint32_t(m >> 32);
  }
  constexpr double uniform(double lo, double hi) { return lo + (hi - lo) * next_double(); }

 private:
  uint64_t m_state = 0;
  uint64_t m_inc;
};

}  // namespace wg
