// Batched improved Perlin noise with Highway, dispatched at run time (foreach_target: every
// x86 target from SSE4 to AVX-512 compiled, the best the CPU has chosen on the first call;
// WG_SIMD forces one for tests). Same algorithm as perlin.h lane by lane: the hashes come
// from gathers into the permutation table, the gradient dot product from Perlin's grad()
// written with lane selects (no branches, no gradient gathers). Results equal the scalar
// path up to floating-point contraction (|Δ| < 1e-6, perlin_test.cpp). Rows of a uniform grid
// go through a table of per-cell coefficients instead (perlin_noise3_row).
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "worldgen/noise/perlin_simd.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include <worldgen/noise/perlin.h>

HWY_BEFORE_NAMESPACE();
namespace wg::noise {
namespace HWY_NAMESPACE {

namespace hn = hwy::HWY_NAMESPACE;

using DF = hn::ScalableTag<float>;
using DI = hn::RebindToSigned<DF>;
using VF = hn::Vec<DF>;
using VI = hn::Vec<DI>;

// grad(h, x, y, z) = ±u ± v, u = h < 8 ? x : y, v = h < 4 ? y : (h == 12 || h == 14 ? x : z)
HWY_INLINE VF grad3(DF df, DI di, VI hash, VF x, VF y, VF z) {
  const VI h = hn::And(hash, hn::Set(di, 15));
  const auto lt8 = hn::RebindMask(df, hn::Lt(h, hn::Set(di, 8)));
  const auto lt4 = hn::RebindMask(df, hn::Lt(h, hn::Set(di, 4)));
  const auto x_for_v = hn::RebindMask(df, hn::Or(hn::Eq(h, hn::Set(di, 12)), hn::Eq(h, hn::Set(di, 14))));
  const VF u = hn::IfThenElse(lt8, x, y);
  const VF v = hn::IfThenElse(lt4, y, hn::IfThenElse(x_for_v, x, z));
  // sign bits: bit 0 flips u, bit 1 flips v (moved to the float sign bit)
  const VI su = hn::ShiftLeft<31>(hn::And(h, hn::Set(di, 1)));
  const VI sv = hn::ShiftLeft<30>(hn::And(h, hn::Set(di, 2)));
  return hn::Add(hn::Xor(u, hn::BitCast(df, su)), hn::Xor(v, hn::BitCast(df, sv)));
}

HWY_INLINE VF grad2(DF df, DI di, VI hash, VF x, VF y) {
  // the eight directions of perlin.h: (±1, ±1) for h < 4, (±1, 0) for 4, 5, (0, ±1) for 6, 7
  const VI h = hn::And(hash, hn::Set(di, 7));
  const VI sx = hn::ShiftLeft<31>(hn::And(h, hn::Set(di, 1)));
  const VI sy = hn::ShiftLeft<30>(hn::And(h, hn::Set(di, 2)));
  const auto lt4 = hn::RebindMask(df, hn::Lt(h, hn::Set(di, 4)));
  const auto lt6 = hn::RebindMask(df, hn::Lt(h, hn::Set(di, 6)));
  const VF zero = hn::Zero(df);
  const VF gx = hn::IfThenElse(lt6, hn::Xor(x, hn::BitCast(df, sx)), zero);
  // h = 6, 7: y with sign from bit 0; h < 4: y with sign from bit 1
  const VF gy4 = hn::Xor(y, hn::BitCast(df, sy));
  const VF gy67 = hn::Xor(y, hn::BitCast(df, sx));
  const VF gy = hn::IfThenElse(lt4, gy4, hn::IfThenElse(lt6, zero, gy67));
  return hn::Add(gx, gy);
}

HWY_INLINE VF fade(DF df, VF t) {
  // t³(t(6t − 15) + 10)
  const VF inner = hn::MulAdd(t, hn::MulAdd(t, hn::Set(df, 6.0f), hn::Set(df, -15.0f)), hn::Set(df, 10.0f));
  return hn::Mul(hn::Mul(hn::Mul(t, t), t), inner);
}

HWY_INLINE VF lerp(VF t, VF a, VF b) { return hn::MulAdd(t, hn::Sub(b, a), a); }

void Noise3Kernel(const int32_t* perm, const float* px, const float* py, const float* pz, float* out, size_t n,
                        size_t& done) {
  const DF df;
  const DI di;
  const size_t N = hn::Lanes(df);
  const VI mask = hn::Set(di, 255);
  const VI one_i = hn::Set(di, 1);
  const VF one = hn::Set(df, 1.0f);
  size_t i = 0;
  for (; i + N <= n; i += N) {
    VF x = hn::LoadU(df, px + i), y = hn::LoadU(df, py + i), z = hn::LoadU(df, pz + i);
    const VF fx = hn::Floor(x), fy = hn::Floor(y), fz = hn::Floor(z);
    const VI X = hn::And(hn::ConvertTo(di, fx), mask), Y = hn::And(hn::ConvertTo(di, fy), mask),
             Z = hn::And(hn::ConvertTo(di, fz), mask);
    x = hn::Sub(x, fx);
    y = hn::Sub(y, fy);
    z = hn::Sub(z, fz);
    const VF u = fade(df, x), v = fade(df, y), w = fade(df, z);
    // hash the eight corners
    const VI A = hn::Add(hn::GatherIndex(di, perm, X), Y);
    const VI B = hn::Add(hn::GatherIndex(di, perm, hn::Add(X, one_i)), Y);
    const VI AA = hn::Add(hn::GatherIndex(di, perm, A), Z), AB = hn::Add(hn::GatherIndex(di, perm, hn::Add(A, one_i)), Z);
    const VI BA = hn::Add(hn::GatherIndex(di, perm, B), Z), BB = hn::Add(hn::GatherIndex(di, perm, hn::Add(B, one_i)), Z);
    const VF x1 = hn::Sub(x, one), y1 = hn::Sub(y, one), z1 = hn::Sub(z, one);
    const auto g = [&](VI idx, VF gx, VF gy, VF gz) { return grad3(df, di, hn::GatherIndex(di, perm, idx), gx, gy, gz); };
    const VF r0 = lerp(v, lerp(u, g(AA, x, y, z), g(BA, x1, y, z)), lerp(u, g(AB, x, y1, z), g(BB, x1, y1, z)));
    const VF r1 = lerp(v, lerp(u, g(hn::Add(AA, one_i), x, y, z1), g(hn::Add(BA, one_i), x1, y, z1)),
                       lerp(u, g(hn::Add(AB, one_i), x, y1, z1), g(hn::Add(BB, one_i), x1, y1, z1)));
    hn::StoreU(lerp(w, r0, r1), df, out + i);
  }
  done = i;
}

void Noise2Kernel(const int32_t* perm, const float* px, const float* py, float* out, size_t n, size_t& done) {
  const DF df;
  const DI di;
  const size_t N = hn::Lanes(df);
  const VI mask = hn::Set(di, 255);
  const VI one_i = hn::Set(di, 1);
  const VF one = hn::Set(df, 1.0f);
  size_t i = 0;
  for (; i + N <= n; i += N) {
    VF x = hn::LoadU(df, px + i), y = hn::LoadU(df, py + i);
    const VF fx = hn::Floor(x), fy = hn::Floor(y);
    const VI X = hn::And(hn::ConvertTo(di, fx), mask), Y = hn::And(hn::ConvertTo(di, fy), mask);
    x = hn::Sub(x, fx);
    y = hn::Sub(y, fy);
    const VF u = fade(df, x), v = fade(df, y);
    const VI A = hn::Add(hn::GatherIndex(di, perm, X), Y);
    const VI B = hn::Add(hn::GatherIndex(di, perm, hn::Add(X, one_i)), Y);
    const VF x1 = hn::Sub(x, one), y1 = hn::Sub(y, one);
    const auto g = [&](VI idx, VF gx, VF gy) { return grad2(df, di, hn::GatherIndex(di, perm, idx), gx, gy); };
    const VF r = lerp(v, lerp(u, g(A, x, y), g(B, x1, y)), lerp(u, g(hn::Add(A, one_i), x, y1), g(hn::Add(B, one_i), x1, y1)));
    hn::StoreU(r, df, out + i);
  }
  done = i;
}

// A row along x from a table of per-cell coefficients (perlin_noise3_row): in the cell of
// lattice column c the noise is α₀ + α₁·f + u(f)·(β₀ + β₁·f), f the fraction in the cell.
void Row3Kernel(const float* a0, const float* a1, const float* b0, const float* b1, int32_t base, int32_t cells, float x0, float dx,
                float* out, size_t n) {
  const DF df;
  const DI di;
  const size_t N = hn::Lanes(df);
  const VF step = hn::Set(df, dx), start = hn::Set(df, x0);
  const VI lo = hn::Zero(di), hi = hn::Set(di, cells - 1), b = hn::Set(di, base);
  VF idx = hn::Iota(df, 0.0f);
  const VF lanes = hn::Set(df, float(N));
  for (size_t i = 0; i < n; i += N) {
    const VF x = hn::MulAdd(idx, step, start);
    const VF fl = hn::Floor(x);
    const VF f = hn::Sub(x, fl);
    // lanes past the end compute a clamped cell and are not stored
    const VI c = hn::Min(hn::Max(hn::Sub(hn::ConvertTo(di, fl), b), lo), hi);
    const VF r = hn::MulAdd(fade(df, f), hn::MulAdd(hn::GatherIndex(df, b1, c), f, hn::GatherIndex(df, b0, c)),
                            hn::MulAdd(hn::GatherIndex(df, a1, c), f, hn::GatherIndex(df, a0, c)));
    if (i + N <= n) hn::StoreU(r, df, out + i);
    else hn::BlendedStore(r, hn::FirstN(df, n - i), df, out + i);
    idx = hn::Add(idx, lanes);
  }
}

// x0 + (first + i)·dx for i < n, as Row3Kernel computes it (one fused multiply-add)
void RowCoordinatesKernel(float x0, float dx, size_t first, float* out, size_t n) {
  const DF df;
  const size_t N = hn::Lanes(df);
  const VF step = hn::Set(df, dx), start = hn::Set(df, x0), lanes = hn::Set(df, float(N));
  VF idx = hn::Iota(df, float(first));
  for (size_t i = 0; i < n; i += N) {
    const VF x = hn::MulAdd(idx, step, start);
    if (i + N <= n) hn::StoreU(x, df, out + i);
    else hn::BlendedStore(x, hn::FirstN(df, n - i), df, out + i);
    idx = hn::Add(idx, lanes);
  }
}

}  // namespace HWY_NAMESPACE
}  // namespace wg::noise
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <mutex>
#include <string_view>
#include <vector>

namespace wg::noise {

HWY_EXPORT(Noise3Kernel);
HWY_EXPORT(Noise2Kernel);
HWY_EXPORT(Row3Kernel);
HWY_EXPORT(RowCoordinatesKernel);

namespace {

// WG_SIMD=sse4|avx2|avx512|best (default best): the targets the dispatch may choose
void choose_targets() {
  static std::once_flag once;
  std::call_once(once, [] {
    const char* env = std::getenv("WG_SIMD");
    if (!env) return;
    const std::string_view v(env);
    int64_t t = 0;
    if (v == "sse4") t = HWY_SSE4;
    else if (v == "avx2") t = HWY_AVX2;
    else if (v == "avx512") t = HWY_AVX3;
    // never a target this CPU lacks (it would fault) or this build did not compile: then the best
    if (t && (hwy::SupportedTargets() & t & HWY_TARGETS)) hwy::SetSupportedTargetsForTest(t | HWY_EMU128 | HWY_SCALAR);
  });
}

}  // namespace

const char* simd_target() {
  choose_targets();
  // the target the dispatch table picks: the best of the supported ones it was compiled for
  const int64_t supported = hwy::SupportedTargets() & HWY_TARGETS;
  return hwy::TargetName(supported & -supported);
}

void perlin_noise3_simd(const int32_t* perm, const float* x, const float* y, const float* z, float* out, size_t n, size_t& done) {
  choose_targets();
  HWY_DYNAMIC_DISPATCH(Noise3Kernel)(perm, x, y, z, out, n, done);
}

void perlin_noise2_simd(const int32_t* perm, const float* x, const float* y, float* out, size_t n, size_t& done) {
  choose_targets();
  HWY_DYNAMIC_DISPATCH(Noise2Kernel)(perm, x, y, out, n, done);
}

void perlin_row_coordinates(float x0, float dx, size_t first, float* out, size_t n) {
  choose_targets();
  HWY_DYNAMIC_DISPATCH(RowCoordinatesKernel)(x0, dx, first, out, n);
}

void perlin_noise3_row(const uint8_t* p, float x0, float dx, float y, float z, float* out, size_t n) {
  if (n == 0) return;
  choose_targets();
  // the row's y and z: lattice rows, fractions and fades once
  const float fly = std::floor(y), flz = std::floor(z);
  const unsigned Y = unsigned(int64_t(fly)) & 255u, Z = unsigned(int64_t(flz)) & 255u;
  const double fy = double(y - fly), fz = double(z - flz);
  const double v = double(detail::fade(float(fy))), w = double(detail::fade(float(fz)));
  // the cells the row's samples fall in (x computed as the kernel does), one spare each side
  const float xa = x0, xb = std::fma(float(n - 1), dx, x0);
  const int32_t first = int32_t(std::floor(std::min(xa, xb))) - 1, last = int32_t(std::floor(std::max(xa, xb))) + 1;
  const int32_t cells = last - first + 1;
  thread_local std::vector<float> table;
  table.resize(size_t(4 * cells));
  float *a0 = table.data(), *a1 = a0 + cells, *b0 = a1 + cells, *b1 = b0 + cells;
  // weights of the four (y, z) corners in the y- and z-lerps: lerp(w, lerp(v, ·, ·), lerp(v, ·, ·))
  const double W[2][2] = {{(1 - v) * (1 - w), (1 - v) * w}, {v * (1 - w), v * w}};
  const double oy[2] = {fy, fy - 1.0}, oz[2] = {fz, fz - 1.0};
  for (int32_t c = 0; c < cells; ++c) {
    const unsigned X = unsigned(first + c) & 255u;
    const unsigned A = p[X] + Y, B = p[X + 1] + Y;
    const unsigned H[2][2] = {{p[A] + Z, p[A + 1] + Z}, {p[B] + Z, p[B + 1] + Z}};  // [dx][dy] + dz
    double s_a0 = 0, s_a1 = 0, s_b0 = 0, s_b1 = 0;
    for (int dy = 0; dy < 2; ++dy)
      for (int dz = 0; dz < 2; ++dz) {
        // n(f) = gx·(f − dx) + gy·(fy − dy) + gz·(fz − dz) for the corners dx = 0 and 1
        double g[2], e[2];
        for (int cx = 0; cx < 2; ++cx) {
          const unsigned h = p[H[cx][dy] + unsigned(dz)] & 15u;
          g[cx] = detail::kGx[h];
          e[cx] = -g[cx] * cx + detail::kGy[h] * oy[dy] + detail::kGz[h] * oz[dz];
        }
        const double wt = W[dy][dz];
        s_a0 += wt * e[0];
        s_a1 += wt * g[0];
        s_b0 += wt * (e[1] - e[0]);
        s_b1 += wt * (g[1] - g[0]);
      }
    a0[c] = float(s_a0), a1[c] = float(s_a1), b0[c] = float(s_b0), b1[c] = float(s_b1);
  }
  HWY_DYNAMIC_DISPATCH(Row3Kernel)(a0, a1, b0, b1, first, cells, x0, dx, out, n);
}

}  // namespace wg::noise
#endif  // HWY_ONCE
