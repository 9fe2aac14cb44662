#include <worldgen/sim/dynamics.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include <worldgen/core/error.h>
#include <worldgen/core/parallel.h>
#include <worldgen/sim/advect_velocity_simd.h>

namespace wg::sim {

BaseState hydrostatic_base(const GridShape& s, const std::function<double(double)>& theta_bar, double surface_pressure,
                           const Constants& k, std::vector<double>& theta_row) {
  BaseState b;
  const double pi0 = std::pow(surface_pressure / k.p0, k.kappa);
  // π at faces by the midpoint rule over each cell (θ̄ at its centre), at centres by a half step
  std::vector<double> pi_face(size_t(s.ny + 1));
  pi_face[0] = pi0;
  theta_row.assign(size_t(s.ny), 0.0);
  for (int j = 0; j < s.ny; ++j) {
    const double th = theta_bar((j + 0.5) * s.dx);
    theta_row[size_t(j)] = th;
    pi_face[size_t(j + 1)] = pi_face[size_t(j)] - k.g / (k.cp * th) * s.dx;
  }
  const auto rho_of = [&](double pi, double th) { return k.p0 * std::pow(pi, 1.0 / k.kappa) / (k.Rd * th * pi); };
  for (int j = 0; j < s.ny; ++j) {
    const double th = theta_row[size_t(j)], pi = pi_face[size_t(j)] - k.g / (k.cp * th) * 0.5 * s.dx;
    b.exner_cell.push_back(pi);
    b.p_cell.push_back(k.p0 * std::pow(pi, 1.0 / k.kappa));
    b.rho_cell.push_back(rho_of(pi, th));
  }
  for (int j = 0; j <= s.ny; ++j) {
    const double th = theta_bar(j * s.dx);
    b.rho_face.push_back(rho_of(pi_face[size_t(j)], th));
  }
  return b;
}

namespace {

// where a point falls along one axis of a lattice: the two points around it and the weight of
// the upper one
struct Axis {
  int lo, hi;
  double f;
};

// trilinear sample of a lattice of values at integer positions (fi, fj, fk) ∈ [0, n) per axis,
// the lattice's point (0,0,0) at world offset `off` (in cells); periodic axes wrap, others clamp
struct Lattice {
  const std::vector<double>* v;
  int n[3];
  double off[3];
  bool wrap[3];
  double at(int i, int j, int k) const { return (*v)[(size_t(k) * size_t(n[1]) + size_t(j)) * size_t(n[0]) + size_t(i)]; }
  [[gnu::always_inline]] Axis axis(double q, int a) const {
    double x = q - off[a];
    if (wrap[a]) {
      // the lattice repeats every n[a] − 1 points when its first and last coincide (faces),
      // every n[a] for cell-type lattices: the caller sets n to the period. Inside one period
      // fmod is the identity, so it is skipped there.
      const double period = double(n[a]);
      if (!(x >= 0.0 && x < period)) {
        x = std::fmod(x, period);
        if (x < 0) x += period;
      }
      const int i0 = int(x);  // x ≥ 0 here: truncation is the floor
      return {i0 % n[a], (i0 + 1) % n[a], x - i0};
    }
    x = std::clamp(x, 0.0, double(n[a] - 1));
    const int i0 = std::min(int(x), n[a] - 1);
    return {i0, std::min(i0 + 1, n[a] - 1), x - i0};
  }
  // the eight corners' weights in the order c = 0 … 7 (bit 0: x upper, bit 1: y, bit 2: z),
  // each (w_x · w_y) · w_z, summed in that order
  [[gnu::always_inline]] double trilinear(const Axis& ax, const Axis& ay, const Axis& az) const {
    const double* d = v->data();
    const size_t n0 = size_t(n[0]), n1 = size_t(n[1]);
    const size_t r00 = (size_t(az.lo) * n1 + size_t(ay.lo)) * n0, r10 = (size_t(az.lo) * n1 + size_t(ay.hi)) * n0;
    const size_t r01 = (size_t(az.hi) * n1 + size_t(ay.lo)) * n0, r11 = (size_t(az.hi) * n1 + size_t(ay.hi)) * n0;
    const size_t i0 = size_t(ax.lo), i1 = size_t(ax.hi);
    const double x0 = 1 - ax.f, x1 = ax.f, y0 = 1 - ay.f, y1 = ay.f, z0 = 1 - az.f, z1 = az.f;
    double r = 0.0;
    r += x0 * y0 * z0 * d[r00 + i0];
    r += x1 * y0 * z0 * d[r00 + i1];
    r += x0 * y1 * z0 * d[r10 + i0];
    r += x1 * y1 * z0 * d[r10 + i1];
    r += x0 * y0 * z1 * d[r01 + i0];
    r += x1 * y0 * z1 * d[r01 + i1];
    r += x0 * y1 * z1 * d[r11 + i0];
    r += x1 * y1 * z1 * d[r11 + i1];
    return r;
  }
  [[gnu::always_inline]] double sample(const double q[3]) const { return trilinear(axis(q[0], 0), axis(q[1], 1), axis(q[2], 2)); }
  // the lattice's value at (i + ½·hx, j + ½·hy, k + ½·hz) in its own points, wrapped or
  // clamped as sample() does: the mean of the 2, 4 or 8 points around it. A face centre lies
  // at such a point of every lattice, so the wind there needs no general interpolation.
  int fix(int c, int a) const {
    if (wrap[a]) return ((c % n[a]) + n[a]) % n[a];
    return std::clamp(c, 0, n[a] - 1);
  }
  double at_half(int i, int j, int k, bool hx, bool hy, bool hz) const {
    const int xs[2] = {fix(i, 0), fix(i + 1, 0)}, ys[2] = {fix(j, 1), fix(j + 1, 1)}, zs[2] = {fix(k, 2), fix(k + 1, 2)};
    const int nxh = hx ? 2 : 1, nyh = hy ? 2 : 1, nzh = hz ? 2 : 1;
    double r = 0.0;
    for (int c = 0; c < nzh; ++c)
      for (int b = 0; b < nyh; ++b)
        for (int a = 0; a < nxh; ++a) r += at(xs[a], ys[b], zs[c]);
    return r * (1.0 / double(nxh * nyh * nzh));
  }
};

// the three face lattices; a periodic x lattice of u uses nx points (face nx ≡ face 0)
struct Lattices {
  Lattice lu, lv, lw;
  std::vector<double> u_periodic, w_periodic;
  Lattices(const FaceVelocity& u, Lateral lat) {
    const GridShape& s = u.shape;
    const bool per = lat == Lateral::Periodic;
    const std::vector<double>* pu = &u.u;
    const std::vector<double>* pw = &u.w;
    int nux = s.nx + 1, nwz = s.nz + 1;
    if (per) {
      // drop the duplicate last face so the lattice has period nx (and nz)
      u_periodic.resize(size_t(s.nx) * size_t(s.ny) * size_t(s.nz));
      for (int k = 0; k < s.nz; ++k)
        for (int j = 0; j < s.ny; ++j)
          for (int i = 0; i < s.nx; ++i) u_periodic[(size_t(k) * size_t(s.ny) + size_t(j)) * size_t(s.nx) + size_t(i)] = u.u[u.iu(i, j, k)];
      w_periodic.assign(u.w.begin(), u.w.begin() + std::ptrdiff_t(size_t(s.nx) * size_t(s.ny) * size_t(s.nz)));
      pu = &u_periodic;
      pw = &w_periodic;
      nux = s.nx;
      nwz = s.nz;
    }
    lu = {pu, {nux, s.ny, s.nz}, {0.0, 0.5, 0.5}, {per, false, per}};
    lv = {&u.v, {s.nx, s.ny + 1, s.nz}, {0.5, 0.0, 0.5}, {per, false, per}};
    lw = {pw, {s.nx, s.ny, nwz}, {0.5, 0.5, 0.0}, {per, false, per}};
  }
  Vec3d at(const GridShape& s, const Vec3d& p) const {
    const double q[3] = {(p.x - s.origin.x) / s.dx, (p.y - s.origin.y) / s.dx, (p.z - s.origin.z) / s.dx};
    return at_cells(q);
  }
  // the wind at q, a position in cells from the grid's origin
  [[gnu::always_inline]] Vec3d at_cells(const double q[3]) const {
    // per axis, two lattices sit at cell centres (offset ½) and share where q falls
    const Axis xh = lv.axis(q[0], 0), yh = lu.axis(q[1], 1), zh = lu.axis(q[2], 2);
    return {lu.trilinear(lu.axis(q[0], 0), yh, zh), lv.trilinear(xh, lv.axis(q[1], 1), zh), lw.trilinear(xh, yh, lw.axis(q[2], 2))};
  }
};

}  // namespace

Vec3d sample_velocity(const FaceVelocity& u, Lateral lateral, const Vec3d& p) { return Lattices(u, lateral).at(u.shape, p); }

struct VelocitySampler::Impl {
  const FaceVelocity& u;
  Lattices lattices;
};

VelocitySampler::VelocitySampler(const FaceVelocity& u, Lateral lateral) : m(new Impl{u, Lattices(u, lateral)}) {}
VelocitySampler::~VelocitySampler() = default;
Vec3d VelocitySampler::operator()(const Vec3d& p) const { return m->lattices.at(m->u.shape, p); }

void advect_velocity(FaceVelocity& u, Lateral lateral, double dt, bool simd) {
  FaceVelocity out(u.shape);
  advect_velocity(u, out, lateral, dt, simd);
  u = std::move(out);
}

void advect_velocity(const FaceVelocity& u, FaceVelocity& out, Lateral lateral, double dt, bool simd) {
  WG_CHECK_MSG(&u != &out, "advect_velocity: the wind cannot be advected into itself");
  const GridShape& s = u.shape;
  if (out.u.size() != u.u.size() || out.v.size() != u.v.size() || out.w.size() != u.w.size()) out = FaceVelocity(s);
  out.shape = s;
  const Lattices L(u, lateral);
  // open sides: every lattice axis clamps, and the rows' faces go through SIMD lanes (the
  // same arithmetic), the faces left over through the loops below
  simd = simd && lateral == Lateral::Open;
  const auto view = [](const Lattice& l) {
    SlLattice v;
    v.v = l.v->data();
    for (int a = 0; a < 3; ++a) v.n[a] = l.n[a], v.off[a] = l.off[a];
    return v;
  };
  const SlLattices sl{view(L.lu), view(L.lv), view(L.lw)};
  // the midpoint backtrace from a face centre q (in cells from the grid's origin) whose wind
  // is v1 (the face's own component and the means of the other two around it): the wind
  // at q − ½Δt·v1 carries the face's value from q − Δt·v(mid)
  const double c = dt / s.dx, hc = 0.5 * dt / s.dx;
  const auto sample_at_foot = [&](const Lattice& own, double qx, double qy, double qz, const Vec3d& v1) {
    const double mid[3] = {qx - v1.x * hc, qy - v1.y * hc, qz - v1.z * hc};
    const Vec3d vm = L.at_cells(mid);
    const double foot[3] = {qx - vm.x * c, qy - vm.y * c, qz - vm.z * c};
    return own.sample(foot);
  };
  // every face from the old wind only: parallel over z-slabs, the same bytes on any thread count
  wg::parallel_for(size_t(s.nz + 1), 1, [&](size_t k0, size_t k1) {
    for (int k = int(k0); k < int(k1); ++k) {
      if (k < s.nz) {
        for (int j = 0; j < s.ny; ++j)
          for (int i = simd ? int(sl_row_simd(sl, 0, j, k, c, hc, &out.u[u.iu(0, j, k)], size_t(s.nx + 1))) : 0; i <= s.nx; ++i) {
            const Vec3d v1(L.lu.at_half(i, j, k, false, false, false), L.lv.at_half(i - 1, j, k, true, true, false),
                           L.lw.at_half(i - 1, j, k, true, false, true));
            out.u[u.iu(i, j, k)] = sample_at_foot(L.lu, i, j + 0.5, k + 0.5, v1);
          }
        for (int j = 0; j <= s.ny; ++j)
          for (int i = simd ? int(sl_row_simd(sl, 1, j, k, c, hc, &out.v[u.iv(0, j, k)], size_t(s.nx))) : 0; i < s.nx; ++i) {
            const Vec3d v1(L.lu.at_half(i, j - 1, k, true, true, false), L.lv.at_half(i, j, k, false, false, false),
                           L.lw.at_half(i, j - 1, k, false, true, true));
            out.v[u.iv(i, j, k)] = sample_at_foot(L.lv, i + 0.5, j, k + 0.5, v1);
          }
      }
      for (int j = 0; j < s.ny; ++j)
        for (int i = simd ? int(sl_row_simd(sl, 2, j, k, c, hc, &out.w[u.iw(0, j, k)], size_t(s.nx))) : 0; i < s.nx; ++i) {
          const Vec3d v1(L.lu.at_half(i, j, k - 1, true, false, true), L.lv.at_half(i, j, k - 1, false, true, true),
                         L.lw.at_half(i, j, k, false, false, false));
          out.w[u.iw(i, j, k)] = sample_at_foot(L.lw, i + 0.5, j + 0.5, k, v1);
        }
    }
  });
}

void add_buoyancy(FaceVelocity& u, const MoistState& s, const SolidMask& solid, const std::vector<double>& theta_v_bar, double dt,
                  const Constants& k, const FaceVelocity* displacing, const BaseState* base) {
  const GridShape& g = u.shape;
  // θ_l = θ − (L_v / c_p π) q_c, which a saturated parcel keeps as it rises or sinks; L_v / c_p π per row
  std::vector<double> lc_pi;
  if (base)
    for (double pi : base->exner_cell) lc_pi.push_back(k.Lv / k.cp / pi);
  const auto theta_l = [&](size_t c, int j) { return s.theta.v[c] - lc_pi[size_t(j)] * s.qc.v[c]; };
  // a cell's air where the step's vertical motion takes it (or its own), before the moist
  // parcel's saturation test
  struct Parcel {
    double th, qv, qc;
    bool moist = false;  // a displaced moist parcel: th, qv, qc follow from qt and Tl
    double qt = 0, thl = 0, Tl = 0;
  };
  const auto parcel = [&](int i, int j, int kk) {
    const size_t c = g.index(i, j, kk);
    Parcel P{s.theta.v[c], s.qv.v[c], s.qc.v[c]};
    const bool below = displacing && j > 0 && !solid.at(i, j - 1, kk), above = displacing && j + 1 < g.ny && !solid.at(i, j + 1, kk);
    if (below || above) {
      // the air where the step's vertical motion takes it: X − dt·v_c·∂X/∂y (centred, one-sided
      // beside a wall or solid), v_c the cell's mean of its two y faces in `displacing`
      const size_t lo = below ? g.index(i, j - 1, kk) : c, hi = above ? g.index(i, j + 1, kk) : c;
      const double vc = 0.5 * (displacing->v[displacing->iv(i, j, kk)] + displacing->v[displacing->iv(i, j + 1, kk)]);
      const double span = double((below ? 1 : 0) + (above ? 1 : 0)) * g.dx;
      if (!base) {
        P.th -= dt * vc * ((s.theta.v[hi] - s.theta.v[lo]) / span);
      } else {
        // moist: the parcel brings its total water q_t and its θ_l, and condenses or
        // evaporates at this cell's pressure, so a saturated updraft warms by its latent heat
        // as it rises (the moist stability), not only by the dry gradient of θ
        const int jl = below ? j - 1 : j, jh = above ? j + 1 : j;
        const double f = dt * vc / span;
        P.moist = true;
        P.qt = std::max(s.qv.v[c] + s.qc.v[c] - f * ((s.qv.v[hi] + s.qc.v[hi]) - (s.qv.v[lo] + s.qc.v[lo])), 0.0);
        P.thl = theta_l(c, j) - f * (theta_l(hi, jh) - theta_l(lo, jl));
        P.Tl = P.thl * base->exner_cell[size_t(j)];
      }
    }
    return P;
  };
  // B from the parcel; `qvs_floor`: a value known to be below q_vs(Tl) (or negative), under
  // which the parcel is unsaturated without its exponential (as in the moist physics,
  // decision 72: the same branch, the same bytes)
  const auto B = [&](Parcel P, int i, int j, int kk, double qvs_floor) {
    const size_t c = g.index(i, j, kk);
    if (P.moist) {
      const double pi = base->exner_cell[size_t(j)], p = base->p_cell[size_t(j)];
      const double qvs = P.qt < qvs_floor ? -1.0 : saturation_mixing_ratio(P.Tl, p);
      if (qvs < 0.0 || P.qt <= qvs) {
        P.th = P.thl, P.qv = P.qt, P.qc = 0.0;
      } else {
        const Adjusted a = saturation_adjustment(P.Tl, P.qt, 0.0, p, k, qvs);
        P.th = a.T / pi, P.qv = a.qv, P.qc = a.qc;
      }
    }
    const double tv = P.th * (1.0 + 0.61 * P.qv), tb = theta_v_bar[size_t(j)];
    return k.g * (tv - tb) / tb - k.g * (P.qc + s.qr.v[c]);
  };
  wg::parallel_for(size_t(g.nz), 1, [&](size_t k0, size_t k1) {
    std::vector<double> slab(size_t(g.nx) * size_t(g.ny));  // B of each fluid cell of a slice, once
    constexpr int kBlock = 16;
    std::array<Parcel, kBlock> parcels;
    // a moist row whose cells and both neighbouring rows are all air: its parcels' q_t, θ_l and
    // T_l in loops over the row (they vectorise), in `parcel`'s expressions and order
    std::vector<double> row_qt(size_t(g.nx)), row_thl(size_t(g.nx)), row_tl(size_t(g.nx));
    std::vector<uint8_t> air_row(size_t(g.ny));
    const size_t nx = size_t(g.nx);
    for (int kk = int(k0); kk < int(k1); ++kk) {
      for (int j = 0; j < g.ny; ++j) {
        const uint8_t* r = solid.solid.data() + g.index(0, j, kk);
        air_row[size_t(j)] = uint8_t(std::none_of(r, r + nx, [](uint8_t v) { return v != 0; }));
      }
      for (int j = 0; j < g.ny; ++j) {
        const bool whole = displacing && base && j > 0 && j + 1 < g.ny && air_row[size_t(j) - 1] && air_row[size_t(j)] && air_row[size_t(j) + 1];
        if (whole) {
          const size_t row = g.index(0, j, kk);
          // the row (j), the one below (j − 1) and the one above (j + 1)
          const double *th = s.theta.v.data() + row, *qv = s.qv.v.data() + row, *qc = s.qc.v.data() + row;
          const double *th_b = th - nx, *qv_b = qv - nx, *qc_b = qc - nx, *th_a = th + nx, *qv_a = qv + nx, *qc_a = qc + nx;
          const double *vlo = displacing->v.data() + displacing->iv(0, j, kk), *vhi = displacing->v.data() + displacing->iv(0, j + 1, kk);
          const double span = 2.0 * g.dx, lc = lc_pi[size_t(j)], lcl = lc_pi[size_t(j) - 1], lch = lc_pi[size_t(j) + 1];
          const double pi = base->exner_cell[size_t(j)];
          for (size_t i = 0; i < nx; ++i) {
            const double vc = 0.5 * (vlo[i] + vhi[i]);
            const double f = dt * vc / span;
            row_qt[i] = std::max(qv[i] + qc[i] - f * ((qv_a[i] + qc_a[i]) - (qv_b[i] + qc_b[i])), 0.0);
            const double thl = (th[i] - lc * qc[i]) - f * ((th_a[i] - lch * qc_a[i]) - (th_b[i] - lcl * qc_b[i]));
            row_thl[i] = thl;
            row_tl[i] = thl * pi;
          }
        }
        for (int i0 = 0; i0 < g.nx; i0 += kBlock) {  // blocks of a row sharing one bound of q_vs
          const int i1 = std::min(g.nx, i0 + kBlock);
          double t_min = std::numeric_limits<double>::infinity();
          for (int i = i0; i < i1; ++i) {
            if (whole) {
              const size_t c = g.index(i, j, kk);
              Parcel& P = parcels[size_t(i - i0)];
              P = Parcel{s.theta.v[c], s.qv.v[c], s.qc.v[c]};
              P.moist = true, P.qt = row_qt[size_t(i)], P.thl = row_thl[size_t(i)], P.Tl = row_tl[size_t(i)];
              t_min = std::min(t_min, P.Tl);
              continue;
            }
            if (solid.at(i, j, kk)) continue;
            parcels[size_t(i - i0)] = parcel(i, j, kk);
            if (parcels[size_t(i - i0)].moist) t_min = std::min(t_min, parcels[size_t(i - i0)].Tl);
          }
          // q_vs increases with T; the margin 1e-9 is far above its rounding
          const double floor = base && t_min >= 150.0 && t_min < 400.0 ? saturation_mixing_ratio(t_min, base->p_cell[size_t(j)]) * (1.0 - 1e-9) : -1.0;
          for (int i = i0; i < i1; ++i)
            if (!solid.at(i, j, kk)) slab[size_t(j) * size_t(g.nx) + size_t(i)] = B(parcels[size_t(i - i0)], i, j, kk, floor);
        }
      }
      for (int j = 1; j < g.ny; ++j)
        for (int i = 0; i < g.nx; ++i) {
          if (solid.at(i, j, kk) || solid.at(i, j - 1, kk)) continue;
          const size_t c = size_t(j) * size_t(g.nx) + size_t(i);
          u.v[u.iv(i, j, kk)] += dt * 0.5 * (slab[c - size_t(g.nx)] + slab[c]);
        }
    }
  });
}

}  // namespace wg::sim
