// SPEC.md §2: improved Perlin noise. The gradient tables in perlin.h are Perlin's
//   grad(h, x, y, z) { h &= 15; u = h < 8 ? x : y; v = h < 4 ? y : (h == 12 || h == 14 ? x : z);
//                      return ((h & 1) ? -u : u) + ((h & 2) ? -v : v); }
// written as coefficients; perlin_test.cpp checks the two agree for every h.
#include <worldgen/noise/perlin.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include <worldgen/core/rng.h>

namespace wg::noise {

namespace {
// Ken Perlin's permutation (the reference implementation of "Improving Noise", 2002).
constexpr uint8_t kPerlinPermutation[256] = {
    151, 160, 137, 91,  90,  15,  131, 13,  201, 95,  96,  53,  194, 233, 7,   225, 140, 36,  103, 30,  69,  142,
    8,   99,  37,  240, 21,  10,  23,  190, 6,   148, 247, 120, 234, 75,  0,   26,  197, 62,  94,  252, 219, 203,
    117, 35,  11,  32,  57,  177, 33,  88,  237, 149, 56,  87,  174, 20,  125, 136, 171, 168, 68,  175, 74,  165,
    71,  134, 139, 48,  27,  166, 77,  146, 158, 231, 83,  111, 229, 122, 60,  211, 133, 230, 220, 105, 92,  41,
    55,  46,  245, 40,  244, 102, 143, 54,  65,  25,  63,  161, 1,   216, 80,  73,  209, 76,  132, 187, 208, 89,
    18,  169, 200, 196, 135, 130, 116, 188, 159, 86,  164, 100, 109, 198, 173, 186, 3,   64,  52,  217, 226, 250,
    124, 123, 5,   202, 38,  147, 118, 126, 255, 82,  85,  212, 207, 206, 59,  227, 47,  16,  58,  17,  182, 189,
    28,  42,  223, 183, 170, 213, 119, 248, 152, 2,   44,  154, 163, 70,  221, 153, 101, 155, 167, 43,  172, 9,
    129, 22,  39,  253, 19,  98,  108, 110, 79,  113, 224, 232, 178, 185, 112, 104, 218, 246, 97,  228, 251, 34,
    242, 193, 238, 210, 144, 12,  191, 179, 162, 241, 81,  51,  145, 235, 249, 14,  239, 107, 49,  192, 214, 31,
    181, 199, 106, 157, 184, 84,  204, 176, 115, 121, 50,  45,  127, 4,   150, 254, 138, 236, 205, 93,  222, 114,
    67,  29,  24,  72,  243, 141, 128, 195, 78,  66,  215, 61,  156, 180};
}  // namespace

Perlin::Perlin(uint64_t seed) : m_seed(seed) {
  std::array<uint8_t, 256> table{};
  if (seed == 0) {
    std::copy(std::begin(kPerlinPermutation), std::end(kPerlinPermutation), table.begin());
  } else {
    std::iota(table.begin(), table.end(), uint8_t(0));
    Pcg32 rng(derive_seed(seed, "perlin.permutation"));
    for (uint32_t i = 255; i > 0; --i) std::swap(table[i], table[rng.next_below(i + 1)]);
  }
  for (size_t i = 0; i < 512; ++i) {
    m_perm[i] = table[i & 255];
    m_perm32[i] = table[i & 255];
  }
}

const std::array<std::array<int8_t, 3>, 16>& Perlin::gradient_table() {
  static const auto table = [] {
    std::array<std::array<int8_t, 3>, 16> t{};
    for (int h = 0; h < 16; ++h) t[size_t(h)] = {detail::kGx[h], detail::kGy[h], detail::kGz[h]};
    return t;
  }();
  return table;
}

void Perlin::noise3(const float* x, const float* y, const float* z, float* out, size_t n) const {
  size_t done = 0;
  perlin_noise3_simd(m_perm32.data(), x, y, z, out, n, done);
  for (size_t i = done; i < n; ++i) out[i] = noise3(x[i], y[i], z[i]);
}

void Perlin::noise3_row(float x0, float dx, float y, float z, float* out, size_t n) const {
  // the table of cells pays where a cell holds several samples; beyond, the batched path
  if (std::fabs(dx) < 0.25f) {
    perlin_noise3_row(m_perm.data(), x0, dx, y, z, out, n);
    return;
  }
  constexpr size_t kChunk = 256;
  float xs[kChunk], ys[kChunk], zs[kChunk];
  for (size_t c0 = 0; c0 < n; c0 += kChunk) {
    const size_t m = std::min(kChunk, n - c0);
    perlin_row_coordinates(x0, dx, c0, xs, m);
    for (size_t i = 0; i < m; ++i) ys[i] = y, zs[i] = z;
    noise3(xs, ys, zs, out + c0, m);
  }
}

void Perlin::noise3_grid(const Vec3f& p0, const Vec3f& step, int nx, int ny, int nz, float* out) const {
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      noise3_row(p0.x, step.x, std::fma(float(j), step.y, p0.y), std::fma(float(k), step.z, p0.z),
                 out + (size_t(k) * size_t(ny) + size_t(j)) * size_t(nx), size_t(nx));
}

void Perlin::noise2(const float* x, const float* y, float* out, size_t n) const {
  size_t done = 0;
  perlin_noise2_simd(m_perm32.data(), x, y, out, n, done);
  for (size_t i = done; i < n; ++i) out[i] = noise2(x[i], y[i]);
}

}  // namespace wg::noise
