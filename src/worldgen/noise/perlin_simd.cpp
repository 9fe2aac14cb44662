// Batched improved Perlin noise with Highway (static dispatch: the target the build's -march
// allows, AVX2 for x86-64-v3). Same algorithm as perlin.h lane by lane: the hashes come from
// gathers into the permutation table, the gradient dot product from Perlin's grad() written
// with lane selects (no branches, no gradient gathers). Results equal the scalar path up to
// floating-point contraction (|Δ| < 1e-6, perlin_test.cpp).
#include <worldgen/noise/perlin.h>

#include <hwy/highway.h>

namespace wg::noise {

namespace hn = hwy::HWY_NAMESPACE;

namespace {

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

}  // namespace

void perlin_noise3_simd(const int32_t* perm, const float* px, const float* py, const float* pz, float* out, size_t n,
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

void perlin_noise2_simd(const int32_t* perm, const float* px, const float* py, float* out, size_t n, size_t& done) {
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

}  // namespace wg::noise
