// Improved Perlin gradient noise (Perlin 2002, "Improving Noise"), 3D and 2D. SPEC.md §2.
//
// Seed 0 uses Perlin's own permutation table, so the reference test vectors of SPEC §2 hold:
// noise(3.14, 42, 7) = 0.136919958784 in double precision. Other seeds shuffle 0..255 with
// PCG32 (Fisher–Yates). The gradient is selected branch-free from a 16-entry table derived
// from Perlin's `grad()` (the branching form slows down when samples stop sharing cells).
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include <worldgen/core/math.h>

namespace wg::noise {

/// @brief A seeded improved-Perlin noise source. Cheap to copy (768 bytes), immutable,
/// thread-safe. All evaluations are pure functions of (seed, position).
class Perlin {
 public:
  /// @brief Perlin's table for seed 0, a PCG32 shuffle of 0..255 otherwise.
  explicit Perlin(uint64_t seed = 0);

  uint64_t seed() const { return m_seed; }

  /// @brief Noise at p, range about [-1, 1], exactly 0 at integer lattice points. ~15 ns.
  template <typename T> T noise3(T x, T y, T z) const;
  template <typename T> T noise2(T x, T y) const;
  float operator()(const Vec3f& p) const { return noise3(p.x, p.y, p.z); }

  /// @brief Batched evaluation over structure-of-arrays input: out[i] = noise3(x[i], y[i], z[i]).
  /// The entry point later SIMD work replaces; the arrays must not alias `out`.
  void noise3(const float* x, const float* y, const float* z, float* out, size_t n) const;
  void noise2(const float* x, const float* y, float* out, size_t n) const;
  /// @brief A row of a uniform grid: out[i] = noise3(x0 + i·dx, y, z), i < n (to ~1e-6).
  void noise3_row(float x0, float dx, float y, float z, float* out, size_t n) const;
  /// @brief A uniform grid: out[(k·ny + j)·nx + i] = noise3(x0 + i·dx, y0 + j·dy, z0 + k·dz),
  /// row by row (FastNoise2's GenUniformGrid3D is this with x0 = xStart·f, dx = f).
  void noise3_grid(const Vec3f& p0, const Vec3f& step, int nx, int ny, int nz, float* out) const;

  /// @brief Gradient table entries (g·(x, y, z) = Perlin's grad(h, x, y, z)), for tests.
  static const std::array<std::array<int8_t, 3>, 16>& gradient_table();

 private:
  uint64_t m_seed;
  std::array<uint8_t, 512> m_perm{};    // the table twice, so perm[i + 1] never wraps
  std::array<int32_t, 512> m_perm32{};  // the same as int32, for SIMD gathers
};

/// @brief SIMD kernels (perlin_simd.cpp): fill out[0, done) with done a multiple of the lane
/// count; the caller finishes the tail with the scalar path.
void perlin_noise3_simd(const int32_t* perm, const float* x, const float* y, const float* z, float* out, size_t n, size_t& done);
/// @brief out[i] = noise3(x0 + i·dx, y, z) for i < n, from the doubled table `perm` (512
/// entries): the row's y and z work done once, four coefficients per lattice cell along x,
/// then per sample the fade and three fused multiply-adds. Equals noise3 to ~1e-6.
void perlin_noise3_row(const uint8_t* perm, float x0, float dx, float y, float z, float* out, size_t n);
/// @brief out[i] = x0 + (first + i)·dx rounded once (a fused multiply-add), i < n: a row's
/// coordinates exactly as perlin_noise3_row computes them, in SIMD (std::fma is a library
/// call on baseline x86-64).
void perlin_row_coordinates(float x0, float dx, size_t first, float* out, size_t n);
/// @brief The SIMD target the batched kernels run on ("AVX3" is AVX-512, "AVX2", "SSE4"…),
/// chosen at run time from what the CPU has; WG_SIMD = sse4 | avx2 | avx512 limits the choice.
const char* simd_target();
void perlin_noise2_simd(const int32_t* perm, const float* x, const float* y, float* out, size_t n, size_t& done);

// ---------------------------------------------------------------------------------------
namespace detail {
template <typename T> constexpr T fade(T t) { return t * t * t * (t * (t * T(6) - T(15)) + T(10)); }
// grad(h, x, y, z) of Perlin 2002 as coefficient tables (see perlin.cpp for the derivation).
inline constexpr int8_t kGx[16] = {1, -1, 1, -1, 1, -1, 1, -1, 0, 0, 0, 0, 1, 0, -1, 0};
inline constexpr int8_t kGy[16] = {1, 1, -1, -1, 0, 0, 0, 0, 1, -1, 1, -1, 1, -1, 1, -1};
inline constexpr int8_t kGz[16] = {0, 0, 0, 0, 1, 1, -1, -1, 1, 1, -1, -1, 0, 1, 0, -1};
// 2D: eight directions, axis and diagonal.
inline constexpr int8_t kG2x[8] = {1, -1, 1, -1, 1, -1, 0, 0};
inline constexpr int8_t kG2y[8] = {1, 1, -1, -1, 0, 0, 1, -1};
template <typename T> inline T grad3(unsigned h, T x, T y, T z) {
  h &= 15u;
  return T(kGx[h]) * x + T(kGy[h]) * y + T(kGz[h]) * z;
}
template <typename T> inline T grad2(unsigned h, T x, T y) {
  h &= 7u;
  return T(kG2x[h]) * x + T(kG2y[h]) * y;
}
}  // namespace detail

template <typename T>
inline T Perlin::noise3(T x, T y, T z) const {
  using detail::fade;
  using detail::grad3;
  const T fx = std::floor(x), fy = std::floor(y), fz = std::floor(z);
  const unsigned X = unsigned(int64_t(fx)) & 255u, Y = unsigned(int64_t(fy)) & 255u, Z = unsigned(int64_t(fz)) & 255u;
  x -= fx; y -= fy; z -= fz;
  const T u = fade(x), v = fade(y), w = fade(z);
  const uint8_t* p = m_perm.data();
  const unsigned A = p[X] + Y, AA = p[A] + Z, AB = p[A + 1] + Z;
  const unsigned B = p[X + 1] + Y, BA = p[B] + Z, BB = p[B + 1] + Z;
  const T x1 = x - T(1), y1 = y - T(1), z1 = z - T(1);
  return lerp(w,
              lerp(v, lerp(u, grad3(p[AA], x, y, z), grad3(p[BA], x1, y, z)),
                   lerp(u, grad3(p[AB], x, y1, z), grad3(p[BB], x1, y1, z))),
              lerp(v, lerp(u, grad3(p[AA + 1], x, y, z1), grad3(p[BA + 1], x1, y, z1)),
                   lerp(u, grad3(p[AB + 1], x, y1, z1), grad3(p[BB + 1], x1, y1, z1))));
}

template <typename T>
inline T Perlin::noise2(T x, T y) const {
  using detail::fade;
  using detail::grad2;
  const T fx = std::floor(x), fy = std::floor(y);
  const unsigned X = unsigned(int64_t(fx)) & 255u, Y = unsigned(int64_t(fy)) & 255u;
  x -= fx; y -= fy;
  const T u = fade(x), v = fade(y);
  const uint8_t* p = m_perm.data();
  const unsigned A = p[X] + Y, B = p[X + 1] + Y;
  const T x1 = x - T(1), y1 = y - T(1);
  return lerp(v, lerp(u, grad2(p[A], x, y), grad2(p[B], x1, y)),
              lerp(u, grad2(p[A + 1], x, y1), grad2(p[B + 1], x1, y1)));
}

}  // namespace wg::noise
