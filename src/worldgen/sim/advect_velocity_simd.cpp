// The wind's semi-Lagrangian step (dynamics.cpp, SPEC.md §7a) on rows of faces with Highway,
// dispatched at run time: the lanes are consecutive faces of a row, the trilinear samples'
// corners come from gathers. Open sides only (every lattice axis clamps); periodic winds and
// the rows' last faces that fill no vector take the scalar path. Lane by lane it is the
// scalar path's arithmetic in its order — the same clamps, truncations, products and sums,
// compiled without contraction into fused multiply–adds (the file's -ffp-contract=off) — so
// both give the same bytes (dynamics_test.cpp compares them).
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "worldgen/sim/advect_velocity_simd.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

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

// Lattice::trilinear: the eight corners in the order c = 0 … 7, each ((w_x · w_y) · w_z) · value
HWY_INLINE V trilinear(D d, const SlLattice& L, const AxisV& ax, const AxisV& ay, const AxisV& az) {
  const V n0 = hn::Set(d, double(L.n[0])), n1 = hn::Set(d, double(L.n[1])), one = hn::Set(d, 1.0);
  const V r00 = hn::Mul(hn::Add(hn::Mul(az.lo, n1), ay.lo), n0), r10 = hn::Mul(hn::Add(hn::Mul(az.lo, n1), ay.hi), n0);
  const V r01 = hn::Mul(hn::Add(hn::Mul(az.hi, n1), ay.lo), n0), r11 = hn::Mul(hn::Add(hn::Mul(az.hi, n1), ay.hi), n0);
  const V x0 = hn::Sub(one, ax.f), x1 = ax.f, y0 = hn::Sub(one, ay.f), y1 = ay.f, z0 = hn::Sub(one, az.f), z1 = az.f;
  V r = hn::Zero(d);
  r = hn::Add(r, hn::Mul(hn::Mul(hn::Mul(x0, y0), z0), at(d, L, r00, ax.lo)));
  r = hn::Add(r, hn::Mul(hn::Mul(hn::Mul(x1, y0), z0), at(d, L, r00, ax.hi)));
  r = hn::Add(r, hn::Mul(hn::Mul(hn::Mul(x0, y1), z0), at(d, L, r10, ax.lo)));
  r = hn::Add(r, hn::Mul(hn::Mul(hn::Mul(x1, y1), z0), at(d, L, r10, ax.hi)));
  r = hn::Add(r, hn::Mul(hn::Mul(hn::Mul(x0, y0), z1), at(d, L, r01, ax.lo)));
  r = hn::Add(r, hn::Mul(hn::Mul(hn::Mul(x1, y0), z1), at(d, L, r01, ax.hi)));
  r = hn::Add(r, hn::Mul(hn::Mul(hn::Mul(x0, y1), z1), at(d, L, r11, ax.lo)));
  r = hn::Add(r, hn::Mul(hn::Mul(hn::Mul(x1, y1), z1), at(d, L, r11, ax.hi)));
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
    for (; i + N <= count; i += N) {
      const V qx = hn::Add(iota, hn::Set(d, double(i)));
      const V x0 = hn::Max(hn::Sub(qx, hn::Set(d, 1.0)), zero), x1 = hn::Min(qx, xmax);  // fix(i − 1), fix(i)
      const V v1x = own(d, hn::LoadU(d, u + i));
      const V v1y = mean4(d, at(d, L.lv, vrow0, x0), at(d, L.lv, vrow0, x1), at(d, L.lv, vrow1, x0), at(d, L.lv, vrow1, x1));
      const V v1z = mean4(d, at(d, L.lw, wrow0, x0), at(d, L.lw, wrow0, x1), at(d, L.lw, wrow1, x0), at(d, L.lw, wrow1, x1));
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
