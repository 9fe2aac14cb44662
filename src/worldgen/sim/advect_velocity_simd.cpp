// The wind's semi-Lagrangian step (dynamics.cpp, SPEC.md §7a) on rows of faces with Highway,
// dispatched at run time: the lanes are consecutive faces of a row, the trilinear samples'
// corners come from loads and permutes where the lanes share their rows, else from gathers
// (decision 76). Open sides only (every lattice axis clamps); periodic winds and
// the rows' last faces that fill no vector take the scalar path. Lane by lane it is the
// scalar path's arithmetic in its order — the same clamps, truncations, products and sums,
// compiled without contraction into fused multiply–adds (the file's -ffp-contract=off) — so
// both give the same bytes (dynamics_test.cpp compares them).
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "worldgen/sim/advect_velocity_simd.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include <algorithm>

#include <worldgen/sim/advect_velocity_simd.h>

HWY_BEFORE_NAMESPACE();
namespace wg::sim {
namespace HWY_NAMESPACE {

namespace hn = hwy::HWY_NAMESPACE;

using D = hn::ScalableTag<double>;
using DI = hn::RebindToSigned<D>;
using V = hn::Vec<D>;

struct AxisV {
  V lo, hi, f;
};

// where q falls along axis a of lattice L: the scalar Lattice::axis without wrap —
// x = clamp(q − off, 0, n − 1), lo = min(⌊x⌋, n − 1), hi = min(lo + 1, n − 1), f = x − lo
HWY_INLINE AxisV axis(D d, const SlLattice& L, V q, int a) {
  V x = hn::Sub(q, hn::Set(d, L.off[a]));
  const V zero = hn::Zero(d), top = hn::Set(d, double(L.n[a] - 1));
  x = hn::IfThenElse(hn::Lt(x, zero), zero, hn::IfThenElse(hn::Lt(top, x), top, x));  // std::clamp's order
  const V lo = hn::Min(hn::Trunc(x), top);
  return {lo, hn::Min(hn::Add(lo, hn::Set(d, 1.0)), top), hn::Sub(x, lo)};
}

// the lattice's value at the points (lattice indices; exact in double) row + col
HWY_INLINE V at(D d, const SlLattice& L, V row, V col) {
  return hn::GatherIndex(d, L.v, hn::ConvertTo(DI(), hn::Add(row, col)));
}

// a[idx] for idx in [0, 2N) of the 2N values a0 ‖ a1 (a two-register permute on AVX-512)
HWY_INLINE V lookup2(D d, V a0, V a1, hn::Vec<DI> idx) {
#if HWY_TARGET == HWY_AVX3 || HWY_TARGET == HWY_AVX3_DL
  (void)d;
  return V{_mm512_permutex2var_pd(a0.raw, idx.raw, a1.raw)};
#else
  const DI di;
  const hn::Vec<DI> n = hn::Set(di, int64_t(hn::Lanes(d)));
  const auto in = hn::IndicesFromVec(d, hn::IfThenElse(hn::Lt(idx, n), idx, hn::Sub(idx, n)));
  return hn::IfThenElse(hn::RebindMask(d, hn::Lt(idx, n)), hn::TableLookupLanes(a0, in), hn::TableLookupLanes(a1, in));
#endif
}

// Lattice::trilinear: the eight corners in the order c = 0 … 7, each ((w_x · w_y) · w_z) · value.
// Where the lanes share their rows along y and z (the usual case: a back-trace moves less
// than a cell, and neighbouring faces the same way), the corners come from loads: plain ones
// where the lanes' x corners are consecutive (a smooth wind), else two loads of each of the
// four rows and a permute where they lie within 2N points; gathers only otherwise (slow on
// every x86 core, and AVX2's permutes of doubles take index arithmetic). The same values, so
// the same bytes.
HWY_INLINE V trilinear(D d, const SlLattice& L, const AxisV& ax, const AxisV& ay, const AxisV& az) {
  const V x0 = hn::Sub(hn::Set(d, 1.0), ax.f), x1 = ax.f, y0 = hn::Sub(hn::Set(d, 1.0), ay.f), y1 = ay.f;
  const V z0 = hn::Sub(hn::Set(d, 1.0), az.f), z1 = az.f;
  const V w000 = hn::Mul(hn::Mul(x0, y0), z0), w100 = hn::Mul(hn::Mul(x1, y0), z0), w010 = hn::Mul(hn::Mul(x0, y1), z0);
  const V w110 = hn::Mul(hn::Mul(x1, y1), z0), w001 = hn::Mul(hn::Mul(x0, y0), z1), w101 = hn::Mul(hn::Mul(x1, y0), z1);
  const V w011 = hn::Mul(hn::Mul(x0, y1), z1), w111 = hn::Mul(hn::Mul(x1, y1), z1);
  V c[8];
  const size_t N = hn::Lanes(d);
  const double ylo = hn::GetLane(ay.lo), zlo = hn::GetLane(az.lo);
  const bool shared = hn::AllTrue(d, hn::Eq(ay.lo, hn::Set(d, ylo))) && hn::AllTrue(d, hn::Eq(az.lo, hn::Set(d, zlo)));
  const double n0d = double(L.n[0]), xl = hn::GetLane(ax.lo);
  // the lanes' rows along y and z: min(lo + 1, n − 1), shared with lo
  const auto row_ptrs = [&](const double* (&rows)[4], size_t b) {
    const double yhi = hn::GetLane(ay.hi), zhi = hn::GetLane(az.hi);
    const size_t n0 = size_t(L.n[0]), n1 = size_t(L.n[1]);
    rows[0] = L.v + (size_t(zlo) * n1 + size_t(ylo)) * n0 + b, rows[1] = L.v + (size_t(zlo) * n1 + size_t(yhi)) * n0 + b;
    rows[2] = L.v + (size_t(zhi) * n1 + size_t(ylo)) * n0 + b, rows[3] = L.v + (size_t(zhi) * n1 + size_t(yhi)) * n0 + b;
  };
  if (shared && xl + double(N) <= n0d - 1.0 && hn::AllTrue(d, hn::Eq(ax.lo, hn::Add(hn::Iota(d, 0.0), hn::Set(d, xl))))) {
    // the lanes' x corners consecutive (a smooth wind: the usual vector): lo = xl + lane and,
    // below the lattice's last point, hi = lo + 1; plain loads
    const double* rows[4];
    row_ptrs(rows, size_t(xl));
    for (int r = 0; r < 4; ++r) c[2 * r] = hn::LoadU(d, rows[r]), c[2 * r + 1] = hn::LoadU(d, rows[r] + 1);
  } else if (const double base = std::min(hn::GetLane(hn::MinOfLanes(d, ax.lo)), n0d - double(2 * N));
             shared && base >= 0.0 && hn::GetLane(hn::MaxOfLanes(d, ax.hi)) - base < double(2 * N)) {
    const auto il = hn::ConvertTo(DI(), hn::Sub(ax.lo, hn::Set(d, base))), ih = hn::ConvertTo(DI(), hn::Sub(ax.hi, hn::Set(d, base)));
    const double* rows[4];
    row_ptrs(rows, size_t(base));
    for (int r = 0; r < 4; ++r) {
      const V a0 = hn::LoadU(d, rows[r]), a1 = hn::LoadU(d, rows[r] + N);
      c[2 * r] = lookup2(d, a0, a1, il);
      c[2 * r + 1] = lookup2(d, a0, a1, ih);
    }
  } else {
    const V n0 = hn::Set(d, double(L.n[0])), n1 = hn::Set(d, double(L.n[1]));
    const V r00 = hn::Mul(hn::Add(hn::Mul(az.lo, n1), ay.lo), n0), r10 = hn::Mul(hn::Add(hn::Mul(az.lo, n1), ay.hi), n0);
    const V r01 = hn::Mul(hn::Add(hn::Mul(az.hi, n1), ay.lo), n0), r11 = hn::Mul(hn::Add(hn::Mul(az.hi, n1), ay.hi), n0);
    c[0] = at(d, L, r00, ax.lo), c[1] = at(d, L, r00, ax.hi), c[2] = at(d, L, r10, ax.lo), c[3] = at(d, L, r10, ax.hi);
    c[4] = at(d, L, r01, ax.lo), c[5] = at(d, L, r01, ax.hi), c[6] = at(d, L, r11, ax.lo), c[7] = at(d, L, r11, ax.hi);
  }
  V r = hn::Zero(d);
  r = hn::Add(r, hn::Mul(w000, c[0]));
  r = hn::Add(r, hn::Mul(w100, c[1]));
  r = hn::Add(r, hn::Mul(w010, c[2]));
  r = hn::Add(r, hn::Mul(w110, c[3]));
  r = hn::Add(r, hn::Mul(w001, c[4]));
  r = hn::Add(r, hn::Mul(w101, c[5]));
  r = hn::Add(r, hn::Mul(w011, c[6]));
  r = hn::Add(r, hn::Mul(w111, c[7]));
  return r;
}

// the mean of four lattice values in the scalar at_half's order, ((((0 + a) + b) + c) + d)·¼
HWY_INLINE V mean4(D d, V a, V b, V c, V e) {
  return hn::Mul(hn::Add(hn::Add(hn::Add(hn::Add(hn::Zero(d), a), b), c), e), hn::Set(d, 0.25));
}
// a lattice value as at_half takes it with no half offsets: (0 + a)·1
HWY_INLINE V own(D d, V a) { return hn::Mul(hn::Add(hn::Zero(d), a), hn::Set(d, 1.0)); }

// the midpoint back-trace from q whose wind is v1, then the face's lattice at the foot
HWY_INLINE V foot_sample(D d, const SlLattices& L, const SlLattice& mine, V qx, V qy, V qz, V v1x, V v1y, V v1z, double c, double hc) {
  const V vhc = hn::Set(d, hc), vc = hn::Set(d, c);
  const V mx = hn::Sub(qx, hn::Mul(v1x, vhc)), my = hn::Sub(qy, hn::Mul(v1y, vhc)), mz = hn::Sub(qz, hn::Mul(v1z, vhc));
  // Lattices::at_cells: per axis, the two lattices at cell centres along it share its position
  const AxisV xh = axis(d, L.lv, mx, 0), yh = axis(d, L.lu, my, 1), zh = axis(d, L.lu, mz, 2);
  const V vx = trilinear(d, L.lu, axis(d, L.lu, mx, 0), yh, zh);
  const V vy = trilinear(d, L.lv, xh, axis(d, L.lv, my, 1), zh);
  const V vz = trilinear(d, L.lw, xh, yh, axis(d, L.lw, mz, 2));
  const V fx = hn::Sub(qx, hn::Mul(vx, vc)), fy = hn::Sub(qy, hn::Mul(vy, vc)), fz = hn::Sub(qz, hn::Mul(vz, vc));
  return trilinear(d, mine, axis(d, mine, fx, 0), axis(d, mine, fy, 1), axis(d, mine, fz, 2));
}

size_t SlRow(const SlLattices& L, int kind, int j, int k, double c, double hc, double* out, size_t count) {
  const D d;
  const size_t N = hn::Lanes(d);
  const int nx = L.lv.n[0], ny = L.lu.n[1], nz = L.lu.n[2];  // cells
  const V iota = hn::Iota(d, 0.0), zero = hn::Zero(d);
  const auto idx = [&](const SlLattice& l, int x, int y, int z) {  // a lattice point's index
    return (size_t(z) * size_t(l.n[1]) + size_t(y)) * size_t(l.n[0]) + size_t(x);
  };
  const auto clamp_index = [](int c_, int n) { return c_ < 0 ? 0 : (c_ > n - 1 ? n - 1 : c_); };
  size_t i = 0;
  if (kind == 0) {  // u faces (i, j, k) at (i, j + ½, k + ½): v and w are the means around them
    const double* u = L.lu.v + idx(L.lu, 0, j, k);
    const V vrow0 = hn::Set(d, double(idx(L.lv, 0, j, k))), vrow1 = hn::Set(d, double(idx(L.lv, 0, j + 1, k)));
    const V wrow0 = hn::Set(d, double(idx(L.lw, 0, j, k))), wrow1 = hn::Set(d, double(idx(L.lw, 0, j, k + 1)));
    const V xmax = hn::Set(d, double(nx - 1)), qy = hn::Set(d, j + 0.5), qz = hn::Set(d, k + 0.5);
    const double *v0 = L.lv.v + idx(L.lv, 0, j, k), *v1 = L.lv.v + idx(L.lv, 0, j + 1, k);
    const double *w0 = L.lw.v + idx(L.lw, 0, j, k), *w1 = L.lw.v + idx(L.lw, 0, j, k + 1);
    for (; i + N <= count; i += N) {
      const V qx = hn::Add(iota, hn::Set(d, double(i)));
      const V x0 = hn::Max(hn::Sub(qx, hn::Set(d, 1.0)), zero), x1 = hn::Min(qx, xmax);  // fix(i − 1), fix(i)
      const V v1x = own(d, hn::LoadU(d, u + i));
      V v1y, v1z;
      if (i >= 1 && i + N <= size_t(nx)) {  // no clamp in the vector: x0 = i − 1 + lane, x1 = i + lane
        v1y = mean4(d, hn::LoadU(d, v0 + i - 1), hn::LoadU(d, v0 + i), hn::LoadU(d, v1 + i - 1), hn::LoadU(d, v1 + i));
        v1z = mean4(d, hn::LoadU(d, w0 + i - 1), hn::LoadU(d, w0 + i), hn::LoadU(d, w1 + i - 1), hn::LoadU(d, w1 + i));
      } else {
        v1y = mean4(d, at(d, L.lv, vrow0, x0), at(d, L.lv, vrow0, x1), at(d, L.lv, vrow1, x0), at(d, L.lv, vrow1, x1));
        v1z = mean4(d, at(d, L.lw, wrow0, x0), at(d, L.lw, wrow0, x1), at(d, L.lw, wrow1, x0), at(d, L.lw, wrow1, x1));
      }
      hn::StoreU(foot_sample(d, L, L.lu, qx, qy, qz, v1x, v1y, v1z, c, hc), d, out + i);
    }
  } else if (kind == 1) {  // v faces (i, j, k) at (i + ½, j, k + ½)
    const int y0 = clamp_index(j - 1, ny), y1 = clamp_index(j, ny);
    const double *u00 = L.lu.v + idx(L.lu, 0, y0, k), *u10 = L.lu.v + idx(L.lu, 0, y1, k);
    const double* v = L.lv.v + idx(L.lv, 0, j, k);
    const double *w00 = L.lw.v + idx(L.lw, 0, y0, k), *w10 = L.lw.v + idx(L.lw, 0, y1, k);
    const double *w01 = L.lw.v + idx(L.lw, 0, y0, k + 1), *w11 = L.lw.v + idx(L.lw, 0, y1, k + 1);
    const V qy = hn::Set(d, double(j)), qz = hn::Set(d, k + 0.5);
    for (; i + N <= count; i += N) {
      const V qx = hn::Add(hn::Add(iota, hn::Set(d, double(i))), hn::Set(d, 0.5));
      const V v1x = mean4(d, hn::LoadU(d, u00 + i), hn::LoadU(d, u00 + i + 1), hn::LoadU(d, u10 + i), hn::LoadU(d, u10 + i + 1));
      const V v1y = own(d, hn::LoadU(d, v + i));
      const V v1z = mean4(d, hn::LoadU(d, w00 + i), hn::LoadU(d, w10 + i), hn::LoadU(d, w01 + i), hn::LoadU(d, w11 + i));
      hn::StoreU(foot_sample(d, L, L.lv, qx, qy, qz, v1x, v1y, v1z, c, hc), d, out + i);
    }
  } else {  // w faces (i, j, k) at (i + ½, j + ½, k)
    const int z0 = clamp_index(k - 1, nz), z1 = clamp_index(k, nz);
    const double *u00 = L.lu.v + idx(L.lu, 0, j, z0), *u01 = L.lu.v + idx(L.lu, 0, j, z1);
    const double *v00 = L.lv.v + idx(L.lv, 0, j, z0), *v10 = L.lv.v + idx(L.lv, 0, j + 1, z0);
    const double *v01 = L.lv.v + idx(L.lv, 0, j, z1), *v11 = L.lv.v + idx(L.lv, 0, j + 1, z1);
    const double* w = L.lw.v + idx(L.lw, 0, j, k);
    const V qy = hn::Set(d, j + 0.5), qz = hn::Set(d, double(k));
    for (; i + N <= count; i += N) {
      const V qx = hn::Add(hn::Add(iota, hn::Set(d, double(i))), hn::Set(d, 0.5));
      const V v1x = mean4(d, hn::LoadU(d, u00 + i), hn::LoadU(d, u00 + i + 1), hn::LoadU(d, u01 + i), hn::LoadU(d, u01 + i + 1));
      const V v1y = mean4(d, hn::LoadU(d, v00 + i), hn::LoadU(d, v10 + i), hn::LoadU(d, v01 + i), hn::LoadU(d, v11 + i));
      const V v1z = own(d, hn::LoadU(d, w + i));
      hn::StoreU(foot_sample(d, L, L.lw, qx, qy, qz, v1x, v1y, v1z, c, hc), d, out + i);
    }
  }
  return i;
}

}  // namespace HWY_NAMESPACE
}  // namespace wg::sim
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace wg::sim {

HWY_EXPORT(SlRow);

size_t sl_row_simd(const SlLattices& lattices, int kind, int j, int k, double c, double hc, double* out, size_t count) {
  return HWY_DYNAMIC_DISPATCH(SlRow)(lattices, kind, j, k, c, hc, out, count);
}

}  // namespace wg::sim
#endif
