#include <worldgen/sim/advect.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <memory>

#include <worldgen/core/error.h>
#include <worldgen/core/parallel.h>
#include <worldgen/sim/advect_face_line.h>

namespace wg::sim {

namespace {

using detail::pick;

template <Limiter L>
inline void face_line(size_t n, const double* F, const uint8_t* ok, const double* qLL, const double* qL, const double* qR,
                      const double* qRR, double* G) {
  using namespace detail;
  if constexpr (L == Limiter::Koren) face_line_koren(n, F, ok, qLL, qL, qR, qRR, G);
  else if constexpr (L == Limiter::MonotonizedCentral) face_line_mc(n, F, ok, qLL, qL, qR, qRR, G);
  else if constexpr (L == Limiter::VanLeer) face_line_van_leer(n, F, ok, qLL, qL, qR, qRR, G);
  else face_line_minmod(n, F, ok, qLL, qL, qR, qRR, G);
}

/// One row of a stage's update (stage, below): out = qs + net · inv_m (keep = 0), or
/// keep · q0 + rest · (qs + net · inv_m), net the row's cells' sums of the fluxes in less
/// those out; a solid cell (its word of `fluid` 0; null: none) keeps its value. Branch-free
/// over the row, compiled for each vector width (WG_SIMD_CLONES): the same values in each.
WG_SIMD_CLONES void update_row(size_t n, const double* gx, const double* gyb, const double* gyt, const double* gzb, const double* gzt,
                               const double* qs, const double* q0, const uint64_t* fluid, double inv_m, double keep, double rest,
                               double* o) {
  if (keep != 0.0) {
    if (fluid) {
      for (size_t i = 0; i < n; ++i) {
        const double net = (gx[i] - gx[i + 1]) + (gyb[i] - gyt[i]) + (gzb[i] - gzt[i]);
        o[i] = pick(fluid[i], keep * q0[i] + rest * (qs[i] + net * inv_m), o[i]);
      }
    } else {
      for (size_t i = 0; i < n; ++i) {
        const double net = (gx[i] - gx[i + 1]) + (gyb[i] - gyt[i]) + (gzb[i] - gzt[i]);
        o[i] = keep * q0[i] + rest * (qs[i] + net * inv_m);
      }
    }
  } else if (fluid) {
    for (size_t i = 0; i < n; ++i) {
      const double net = (gx[i] - gx[i + 1]) + (gyb[i] - gyt[i]) + (gzb[i] - gzt[i]);
      o[i] = pick(fluid[i], qs[i] + net * inv_m, o[i]);
    }
  } else {
    for (size_t i = 0; i < n; ++i) {
      const double net = (gx[i] - gx[i + 1]) + (gyb[i] - gyt[i]) + (gzb[i] - gzt[i]);
      o[i] = qs[i] + net * inv_m;
    }
  }
}

// ---- the setting shared by all fields and stages of one call ---------------------------------

/// Where cell c of an axis of n cells lies: wrapped where periodic, −1 where it is missing.
inline int along(int c, int n, bool periodic) {
  if (c >= 0 && c < n) return c;
  return periodic ? ((c % n) + n) % n : -1;
}

/// The cells LL, L, R, RR along an axis of n cells around its face f (between cells f − 1 and
/// f), wrapped where periodic, −1 where missing.
struct Stencil {
  int LL, L, R, RR;
};
inline Stencil stencil(int f, int n, bool periodic) {
  return {along(f - 2, n, periodic), along(f - 1, n, periodic), along(f, n, periodic), along(f + 1, n, periodic)};
}

}  // namespace

/// What the fluxes need of the grid besides the velocity, made once per domain: which faces
/// are open to flux and which of each face's outer neighbours are there.
struct AdvectGeometry::Impl {
  GridShape s;
  const uint8_t* solid = nullptr;  // null: no solid cells
  bool px = true, pz = true;       // periodic x, z
  Limiter limiter = Limiter::Koren;
  bool skip_zero_rows = true;
  std::vector<double> rho_cell, rho_face;  // ρ₀ per cell row, per face row
  std::vector<uint8_t> cx, cy, cz;  // per face (FaceVelocity layout): 1 where open to flux
  std::vector<uint8_t> ox, oy, oz;  // per face: bit 0 the cell behind L is there, bit 1 the one beyond R
  std::vector<double> inv_mass;     // 1 / (ρ₀_cell dx³) per row
  std::vector<uint8_t> solid_rows;  // per row (k·ny + j): any solid cell in it (only with solids)

  bool fluid(size_t c) const { return solid == nullptr || solid[c] == 0; }
  size_t ux(int i, int j, int k) const { return (size_t(k) * size_t(s.ny) + size_t(j)) * size_t(s.nx + 1) + size_t(i); }
  size_t vy(int i, int j, int k) const { return (size_t(k) * size_t(s.ny + 1) + size_t(j)) * size_t(s.nx) + size_t(i); }
  size_t wz(int i, int j, int k) const { return (size_t(k) * size_t(s.ny) + size_t(j)) * size_t(s.nx) + size_t(i); }

  /// The mass fluxes F = ρ₀_face u dx² dt of a row of faces, 0 where closed: the x faces
  /// 0 … nx of row (j, k) (Periodic: face nx is face 0), the y faces of face row jf in layer
  /// k (the walls jf = 0 and jf = ny: 0), the z faces of face layer kk in row j (Periodic:
  /// layer nz is layer 0).
  void x_fluxes(const FaceVelocity& vel, double area_dt, int j, int k, double* F) const {
    const double m = rho_cell[size_t(j)] * area_dt;
    const double* u = &vel.u[vel.iu(0, j, k)];
    const uint8_t* c = &cx[ux(0, j, k)];
    for (int i = 0; i <= s.nx; ++i) F[i] = c[i] ? m * u[i] : 0.0;
    if (px) F[s.nx] = F[0];
  }
  void y_fluxes(const FaceVelocity& vel, double area_dt, int jf, int k, double* F) const {
    if (jf == 0 || jf == s.ny) {
      std::fill_n(F, s.nx, 0.0);
      return;
    }
    const double m = rho_face[size_t(jf)] * area_dt;
    const double* v = &vel.v[vel.iv(0, jf, k)];
    const uint8_t* c = &cy[vy(0, jf, k)];
    for (int i = 0; i < s.nx; ++i) F[i] = c[i] ? m * v[i] : 0.0;
  }
  void z_fluxes(const FaceVelocity& vel, double area_dt, int kk, int j, double* F) const {
    const double m = rho_cell[size_t(j)] * area_dt;
    const double* w = &vel.w[vel.iw(0, j, kk < s.nz || !pz ? kk : 0)];
    const uint8_t* c = &cz[wz(0, j, kk)];
    for (int i = 0; i < s.nx; ++i) F[i] = c[i] ? m * w[i] : 0.0;
  }
};

namespace {

using Geometry = AdvectGeometry::Impl;

/// The mass fluxes of one step over a geometry.
struct Setup {
  const Geometry* g = nullptr;
  std::vector<double> fx, fy, fz;  // mass flux over dt per face, kg, FaceVelocity layout; 0 where closed
};

void check_domain(const GridShape& s, const AdvectDomain& d) {
  WG_CHECK_MSG(s.nx > 0 && s.ny > 0 && s.nz > 0 && s.dx > 0.0, "advect: empty grid {}x{}x{}", s.nx, s.ny, s.nz);
  WG_CHECK_MSG(d.base != nullptr && d.base->rho_cell.size() == size_t(s.ny) && d.base->rho_face.size() == size_t(s.ny + 1),
               "advect: base state needs rho_cell [ny] and rho_face [ny + 1]");
  WG_CHECK_MSG(d.solid == nullptr || (d.solid->shape.nx == s.nx && d.solid->shape.ny == s.ny &&
                                      d.solid->shape.nz == s.nz && d.solid->solid.size() == s.cells()),
               "advect: solid mask does not match the grid");
}

void check_velocity(const FaceVelocity& vel, const GridShape& g, double dt) {
  const GridShape& s = vel.shape;
  WG_CHECK_MSG(s.nx == g.nx && s.ny == g.ny && s.nz == g.nz && s.dx == g.dx,
               "advect: velocity grid {}x{}x{} of {} m against the domain's {}x{}x{} of {} m", s.nx, s.ny, s.nz, s.dx, g.nx, g.ny, g.nz,
               g.dx);
  WG_CHECK_MSG(vel.u.size() == size_t(s.nx + 1) * size_t(s.ny) * size_t(s.nz) &&
                   vel.v.size() == size_t(s.nx) * size_t(s.ny + 1) * size_t(s.nz) &&
                   vel.w.size() == size_t(s.nx) * size_t(s.ny) * size_t(s.nz + 1),
               "advect: face velocity arrays do not match the grid");
  WG_CHECK_MSG(std::isfinite(dt) && dt >= 0.0, "advect: dt = {}", dt);
}

void check_inputs(const FaceVelocity& vel, const AdvectDomain& d, double dt) {
  check_domain(vel.shape, d);
  check_velocity(vel, vel.shape, dt);
}

/// Which faces are open to flux and which of each face's outer neighbours are there.
std::shared_ptr<const Geometry> make_geometry(const GridShape& shape, const AdvectDomain& d) {
  check_domain(shape, d);
  auto g = std::make_shared<Geometry>();
  Geometry& st = *g;
  st.s = shape;
  const GridShape& s = st.s;
  const int nx = s.nx, ny = s.ny, nz = s.nz;
  st.solid = d.solid ? d.solid->solid.data() : nullptr;
  st.px = d.x == Lateral::Periodic;
  st.pz = d.z == Lateral::Periodic;
  st.limiter = d.limiter;
  st.skip_zero_rows = d.skip_zero_rows;
  st.rho_cell = d.base->rho_cell;
  st.rho_face = d.base->rho_face;
  const size_t nu = size_t(nx + 1) * size_t(ny) * size_t(nz), nv = size_t(nx) * size_t(ny + 1) * size_t(nz),
               nw = size_t(nx) * size_t(ny) * size_t(nz + 1);
  st.cx.assign(nu, 0);
  st.cy.assign(nv, 0);
  st.cz.assign(nw, 0);
  st.ox.assign(nu, 0);
  st.oy.assign(nv, 0);
  st.oz.assign(nw, 0);
  st.inv_mass.resize(size_t(ny));
  for (int j = 0; j < ny; ++j) st.inv_mass[size_t(j)] = 1.0 / (d.base->rho_cell[size_t(j)] * s.cell_volume());
  // 1 per fluid cell; a missing row reads as `none` where a face asks whether its outer cells
  // are there, as `ones` where an open side's face asks whether its outside closes it
  std::vector<uint8_t> there(s.cells(), 1);
  if (st.solid) {
    for (size_t c = 0; c < s.cells(); ++c) there[c] = st.solid[c] == 0;
    st.solid_rows.assign(size_t(ny) * size_t(nz), 0);
    for (size_t r = 0; r < st.solid_rows.size(); ++r)
      st.solid_rows[r] = uint8_t(std::any_of(st.solid + r * size_t(nx), st.solid + (r + 1) * size_t(nx), [](uint8_t v) { return v != 0; }));
  }
  const std::vector<uint8_t> none(size_t(nx), 0), ones(size_t(nx), 1);
  parallel_for(size_t(nz), 1, [&](size_t k0, size_t k1) {
    std::vector<uint8_t> pad(size_t(nx) + 4, 0);  // a row of flags with two more each side
    for (int k = int(k0); k < int(k1); ++k)
      for (int j = 0; j < ny; ++j) {
        const size_t row = s.index(0, j, k);
        // x faces of row (j, k): face i has cells i − 2 … i + 1 at pad[i … i + 3]
        std::copy_n(&there[row], nx, pad.begin() + 2);
        for (int e : {-2, -1, nx, nx + 1}) pad[size_t(e + 2)] = st.px ? there[row + size_t(along(e, nx, true))] : 0;
        uint8_t* c = &st.cx[st.ux(0, j, k)];
        uint8_t* ok = &st.ox[st.ux(0, j, k)];
        for (int i = 0; i <= nx; ++i) c[i] = uint8_t(pad[size_t(i) + 1] && pad[size_t(i) + 2]);
        for (int i = 0; i <= nx; ++i) ok[i] = uint8_t(pad[size_t(i)] | pad[size_t(i) + 3] << 1);
        if (st.px) {  // the face nx is the face 0
          c[nx] = c[0];
          ok[nx] = ok[0];
        } else {  // an open side's face is closed only by its one cell
          c[0] = pad[2];
          c[nx] = pad[size_t(nx) + 1];
        }
        // y faces of row j; the walls j = 0 and j = ny stay closed
        if (j > 0) {
          const uint8_t* tL = &there[s.index(0, j - 1, k)];
          const uint8_t* tR = &there[row];
          const uint8_t* tLL = j >= 2 ? tL - nx : none.data();
          const uint8_t* tRR = j + 1 < ny ? tR + nx : none.data();
          for (int i = 0; i < nx; ++i) st.cy[st.vy(i, j, k)] = uint8_t(tL[i] && tR[i]);
          for (int i = 0; i < nx; ++i) st.oy[st.vy(i, j, k)] = uint8_t(tLL[i] | tRR[i] << 1);
        }
        // z faces of layer k (and of layer nz, by the last slab); Periodic: layer nz is layer 0
        for (int kk = k; kk <= (k + 1 == nz ? nz : k); ++kk) {
          const Stencil t = stencil(kk, nz, st.pz);
          auto layer_of = [&](int cl, const std::vector<uint8_t>& missing) {
            return cl >= 0 ? &there[s.index(0, j, cl)] : missing.data();
          };
          const uint8_t *tLL = layer_of(t.LL, none), *tL = layer_of(t.L, ones), *tR = layer_of(t.R, ones), *tRR = layer_of(t.RR, none);
          for (int i = 0; i < nx; ++i) st.cz[st.wz(i, j, kk)] = uint8_t(tL[i] && tR[i]);
          for (int i = 0; i < nx; ++i) st.oz[st.wz(i, j, kk)] = uint8_t(tLL[i] | tRR[i] << 1);
        }
      }
  });
  return g;
}

/// Mass fluxes F = ρ₀_face u dx² dt on every face open to flux (zero elsewhere), into the
/// setup's arrays (kept from its last step: every face is written).
void make_fluxes(Setup& st, const FaceVelocity& vel, double dt) {
  const Geometry& g = *st.g;
  check_velocity(vel, g.s, dt);
  const GridShape& s = g.s;
  st.fx.resize(vel.u.size());
  st.fy.resize(vel.v.size());
  st.fz.resize(vel.w.size());
  const double area_dt = s.dx * s.dx * dt;
  parallel_for(size_t(s.nz), 1, [&](size_t k0, size_t k1) {
    for (int k = int(k0); k < int(k1); ++k)
      for (int j = 0; j < s.ny; ++j) {
        g.x_fluxes(vel, area_dt, j, k, &st.fx[g.ux(0, j, k)]);
        g.y_fluxes(vel, area_dt, j, k, &st.fy[g.vy(0, j, k)]);
        if (j + 1 == s.ny) g.y_fluxes(vel, area_dt, s.ny, k, &st.fy[g.vy(0, s.ny, k)]);
        for (int kk = k; kk <= (k + 1 == s.nz ? s.nz : k); ++kk) g.z_fluxes(vel, area_dt, kk, j, &st.fz[g.wz(0, j, kk)]);
      }
  });
}

// ---- one forward-Euler evaluation: the face fluxes G = F · q_face of a state ------------------

struct Inflows {
  std::array<std::vector<double>, 4> side;  // per Side, per row j
};

Inflows tabulate(const InflowValue& f, const Setup& st) {
  Inflows in;
  for (int sd = 0; sd < 4; ++sd) {
    const bool open = sd < 2 ? !st.g->px : !st.g->pz;
    in.side[size_t(sd)].assign(size_t(st.g->s.ny), 0.0);
    if (open && f)
      for (int j = 0; j < st.g->s.ny; ++j) in.side[size_t(sd)][size_t(j)] = f(Side(sd), j);
  }
  return in;
}

/// An open side's face: the inflow value coming in, the adjacent cell's value going out.
inline double open_side_flux(double F, bool low_side, double q_in, double q_cell) {
  return F * ((F > 0.0) == low_side ? q_in : q_cell);
}

/// The fluxes through the open sides' faces in one stage (kg of q over dt, positive along
/// +x / +z), per row: x sides indexed k·ny + j, z sides j·nx + i.
struct SideFluxes {
  std::vector<double> x0, x1, z0, z1;
};

/// G = F · q_face along the rows of faces, from the cell values q (finite everywhere: solid
/// cells hold 0). Each writes one row of faces.
template <Limiter L>
struct RowFluxes {
  const Setup& st;
  const double* q;
  const Inflows& in;
  int nx, ny, nz;
  size_t layer;

  /// x faces 0 … nx of row (j, k): face i reads cells i − 2 … i + 1, pad[i … i + 3]
  void x(int j, int k, std::vector<double>& pad, double* G) const {
    const size_t row = st.g->s.index(0, j, k);
    std::copy_n(q + row, nx, pad.begin() + 2);
    if (st.g->px)
      for (int e : {-2, -1, nx, nx + 1}) pad[size_t(e + 2)] = q[row + size_t(along(e, nx, true))];
    const double* F = &st.fx[st.g->ux(0, j, k)];
    face_line<L>(size_t(nx) + 1, F, &st.g->ox[st.g->ux(0, j, k)], pad.data(), pad.data() + 1, pad.data() + 2, pad.data() + 3, G);
    if (!st.g->px) {
      G[0] = open_side_flux(F[0], true, in.side[0][size_t(j)], q[row]);
      G[nx] = open_side_flux(F[nx], false, in.side[1][size_t(j)], q[row + size_t(nx - 1)]);
    }
  }
  /// y faces of face row jf (between cell rows jf − 1 and jf) in layer k; the walls jf = 0
  /// and jf = ny carry nothing. Rows jf − 2 … jf + 1, a missing one replaced by one there.
  void y(int jf, int k, double* G) const {
    if (jf == 0 || jf == ny) {
      std::fill_n(G, nx, 0.0);
      return;
    }
    const double* rL = q + st.g->s.index(0, jf - 1, k);
    const double* rR = q + st.g->s.index(0, jf, k);
    face_line<L>(size_t(nx), &st.fy[st.g->vy(0, jf, k)], &st.g->oy[st.g->vy(0, jf, k)], jf >= 2 ? rL - nx : rL, rL, rR,
                 jf + 1 < ny ? rR + nx : rR, G);
  }
  /// z faces of face layer kk (between cell layers kk − 1 and kk; periodic: layer nz is 0),
  /// row j
  void z(int kk, int j, double* G) const {
    const double* Fz = &st.fz[st.g->wz(0, j, kk)];
    const Stencil t = stencil(kk, nz, st.g->pz);
    auto layer_row = [&](int c, int fallback) { return q + size_t(c >= 0 ? c : fallback) * layer + size_t(j) * size_t(nx); };
    const double* zL = layer_row(t.L, t.R);
    const double* zR = layer_row(t.R, t.L);
    face_line<L>(size_t(nx), Fz, &st.g->oz[st.g->wz(0, j, kk)], layer_row(t.LL, t.L >= 0 ? t.L : t.R), zL, zR,
                 layer_row(t.RR, t.R >= 0 ? t.R : t.L), G);
    if (!st.g->pz && (kk == 0 || kk == nz)) {
      const double qin = in.side[kk == 0 ? 2 : 3][size_t(j)];
      const double* cell = kk == 0 ? zR : zL;
      for (int i = 0; i < nx; ++i) G[i] = open_side_flux(Fz[i], kk == 0, qin, cell[i]);
    }
  }
};

/// One forward-Euler stage, fused: out = qs + divergence of G(q) (keep = 0), or
/// keep·q0 + (1 − keep)·(qs + divergence of G(q)); fluid cells only. The fluxes are made row by row and
/// used at once, never stored whole (the transport is bound by memory traffic): each slab of
/// layers keeps the z fluxes of its current layer's bottom and top, each row the y fluxes of
/// its bottom and top. A face's flux is the same number whichever cell or slab computes it, so
/// what leaves one cell enters its neighbour exactly. Records the open sides' fluxes.
template <Limiter L>
void stage(const Setup& st, const double* q, const Inflows& in, const double* q0, const double* qs, double* out, double keep,
           SideFluxes& sides) {
  const GridShape& s = st.g->s;
  const double rest = 1.0 - keep;
  const int nx = s.nx, ny = s.ny, nz = s.nz;
  const size_t layer = size_t(nx) * size_t(ny);
  const RowFluxes<L> rows{st, q, in, nx, ny, nz, layer};
  // Rows of zeros carry nothing: a face whose two cells (and, on an open side, whose inflow
  // value) are 0 has the flux 0 exactly — the upwind cell's value is 0 and its limited slope
  // too, since with q = q_ahead every limiter's slope is 0 — so it is set rather than computed.
  // Cloud water and rain are 0 in most of the box, a tracer in the other masses'.
  std::vector<uint8_t> live(size_t(ny) * size_t(nz), 0);  // per row (k·ny + j): any value ≠ 0
  parallel_for(size_t(nz), 1, [&](size_t k0, size_t k1) {
    for (size_t r = k0 * size_t(ny); r < k1 * size_t(ny); ++r) {
      // v ≠ 0 (±0 are zero) as its bits without the sign: 64-bit words throughout, so the
      // loop vectorises 8 wide (a byte result would make it 64 wide, the row mostly scalar)
      const double* v = q + r * size_t(nx);
      uint64_t any = st.g->skip_zero_rows ? 0 : 1;
      for (int i = 0; i < nx; ++i) any |= std::bit_cast<uint64_t>(v[i]) << 1;
      live[r] = uint8_t(any != 0);
    }
  });
  std::array<std::vector<uint8_t>, 4> inflow;  // per open side and row j: its inflow value ≠ 0
  for (int sd = 0; sd < 4; ++sd) {
    inflow[size_t(sd)].assign(size_t(ny), 0);
    for (int j = 0; j < ny; ++j) inflow[size_t(sd)][size_t(j)] = uint8_t(in.side[size_t(sd)][size_t(j)] != 0.0);
  }
  const auto live_row = [&](int j, int k) { return live[size_t(k) * size_t(ny) + size_t(j)] != 0; };
  const auto x_live = [&](int j, int k) {
    return live_row(j, k) || (!st.g->px && (inflow[0][size_t(j)] || inflow[1][size_t(j)]));
  };
  const auto y_live = [&](int jf, int k) {  // the walls jf = 0 and jf = ny carry nothing anyway
    return (jf > 0 && live_row(jf - 1, k)) || (jf < ny && live_row(jf, k));
  };
  const auto z_live = [&](int kk, int j) {
    const Stencil t = stencil(kk, nz, st.g->pz);
    if ((t.L >= 0 && live_row(j, t.L)) || (t.R >= 0 && live_row(j, t.R))) return true;
    return !st.g->pz && ((kk == 0 && inflow[2][size_t(j)]) || (kk == nz && inflow[3][size_t(j)]));
  };
  // slabs of several layers, so that few z faces are computed twice (once by each slab)
  parallel_for(size_t(nz), std::max<size_t>(1, size_t(nz) / 16), [&](size_t k0, size_t k1) {
    const size_t n = size_t(nx);
    std::vector<double> pad(n + 4, 0.0), gx(n + 1), gy_bottom(n), gy_top(n), gz_bottom(layer), gz_top(layer);
    std::vector<uint64_t> fluid_mask(n);
    const auto z_row = [&](int kk, int j, double* G) {
      if (z_live(kk, j)) rows.z(kk, j, G);
      else std::fill_n(G, n, 0.0);
    };
    const auto y_row = [&](int jf, int k, double* G) {
      if (y_live(jf, k)) rows.y(jf, k, G);
      else std::fill_n(G, n, 0.0);
    };
    for (int j = 0; j < ny; ++j) z_row(int(k0), j, &gz_bottom[size_t(j) * size_t(nx)]);
    for (int k = int(k0); k < int(k1); ++k) {
      for (int j = 0; j < ny; ++j) z_row(k + 1, j, &gz_top[size_t(j) * size_t(nx)]);
      y_row(0, k, gy_bottom.data());
      for (int j = 0; j < ny; ++j) {
        if (x_live(j, k)) rows.x(j, k, pad, gx.data());
        else std::fill(gx.begin(), gx.end(), 0.0);
        if (!st.g->px) {
          sides.x0[size_t(k) * size_t(ny) + size_t(j)] = gx[0];
          sides.x1[size_t(k) * size_t(ny) + size_t(j)] = gx[size_t(nx)];
        }
        y_row(j + 1, k, gy_top.data());
        const double inv_m = st.g->inv_mass[size_t(j)];
        const double* gzb = &gz_bottom[size_t(j) * size_t(nx)];
        const double* gzt = &gz_top[size_t(j) * size_t(nx)];
        const size_t row = s.index(0, j, k);
        // branch-free over the row (it vectorises): a solid cell keeps its value in `out`, by
        // a mask of 64-bit words made in a loop of its own (bytes in the update's loop would
        // make its vectors 64 cells wide, most of a row left to the scalar remainder)
        const uint64_t* keep_row = nullptr;
        if (st.g->solid && st.g->solid_rows[size_t(k) * size_t(ny) + size_t(j)]) {
          const uint8_t* solid_row = st.g->solid + row;
          for (int i = 0; i < nx; ++i) fluid_mask[size_t(i)] = uint64_t(0) - uint64_t(solid_row[i] == 0);
          keep_row = fluid_mask.data();
        }
        update_row(n, gx.data(), gy_bottom.data(), gy_top.data(), gzb, gzt, qs + row, q0 + row, keep_row, inv_m, keep, rest, out + row);
        gy_bottom.swap(gy_top);
      }
      if (!st.g->pz && k == 0) std::copy(gz_bottom.begin(), gz_bottom.end(), sides.z0.begin());
      if (!st.g->pz && k == nz - 1) std::copy(gz_top.begin(), gz_top.end(), sides.z1.begin());
      gz_bottom.swap(gz_top);
    }
  });
}

void stage(const Setup& st, const double* q, const Inflows& in, const double* q0, const double* qs, double* out, double keep,
           SideFluxes& sides) {
  switch (st.g->limiter) {
    case Limiter::Koren: return stage<Limiter::Koren>(st, q, in, q0, qs, out, keep, sides);
    case Limiter::MonotonizedCentral: return stage<Limiter::MonotonizedCentral>(st, q, in, q0, qs, out, keep, sides);
    case Limiter::VanLeer: return stage<Limiter::VanLeer>(st, q, in, q0, qs, out, keep, sides);
    case Limiter::Minmod: return stage<Limiter::Minmod>(st, q, in, q0, qs, out, keep, sides);
  }
}

/// The mass entering through open sides in one stage, summed in a fixed order.
double boundary_mass(const Setup& st, const SideFluxes& b) {
  CompensatedSum sum;
  if (!st.g->px)
    for (size_t r = 0; r < b.x0.size(); ++r) sum.add(b.x0[r]), sum.add(-b.x1[r]);
  if (!st.g->pz)
    for (size_t r = 0; r < b.z0.size(); ++r) sum.add(b.z0[r]), sum.add(-b.z1[r]);
  return sum.value();
}

/// The buffers of one call, reused field after field.
struct Work {
  SideFluxes sides;
  std::vector<double> q1, q2;  // the inner stages, in turn; their solid cells stay 0
  std::vector<double> clean;   // the field with its solid cells read as 0 (only with solids)
};

/// One step of one field by SSP-RK(s, 2), s = `stages` ≥ 2 (Spiteri & Ruuth 2002's optimal
/// second-order family): s − 1 forward-Euler stages, each over the step's fluxes `st` (made for
/// dt / (s − 1)), then u ← u₀/s + (s − 1)/s · (u_{s−1} + L(u_{s−1})). Every stage is a forward
/// Euler step of Courant C / (s − 1), and the result a convex combination of them, so the
/// positivity bound of one stage holds for a step of Courant (s − 1)·kAdvectCourantLimit; s = 2
/// is Heun's SSP-RK2. Returns the boundary mass: (s − 1)/s times the stages' sum.
double step(const Setup& st, ScalarField& field, const InflowValue& inflow, int stages, Work& w) {
  WG_CHECK_MSG(field.shape.nx == st.g->s.nx && field.shape.ny == st.g->s.ny && field.shape.nz == st.g->s.nz &&
                   field.v.size() == st.g->s.cells(),
               "advect: field {}x{}x{} does not match the grid {}x{}x{}", field.shape.nx, field.shape.ny,
               field.shape.nz, st.g->s.nx, st.g->s.ny, st.g->s.nz);
  const Inflows in = tabulate(inflow, st);
  double* q = field.v.data();
  const double* src = q;
  if (st.g->solid) {  // whatever the caller keeps in solid cells never enters a sum
    // rows without solids as they are; a byte's test beside doubles would make the whole loop's
    // vectors 64 cells wide (decision 73), so only the rows with solids take it
    const size_t nx = size_t(st.g->s.nx), ny = size_t(st.g->s.ny);
    parallel_for(size_t(st.g->s.nz), 1, [&](size_t k0, size_t k1) {
      for (size_t r = k0 * ny; r < k1 * ny; ++r) {
        const size_t c0 = r * nx;
        if (!st.g->solid_rows[r]) {
          std::copy_n(q + c0, nx, w.clean.data() + c0);
          continue;
        }
        for (size_t c = c0; c < c0 + nx; ++c) w.clean[c] = st.g->solid[c] ? 0.0 : q[c];
      }
    });
    src = w.clean.data();
  }
  const double share = double(stages - 1) / double(stages);
  double mass = 0.0;
  // stages 1 … s − 1: u_i = u_{i−1} + L(u_{i−1}), in q1 and q2 by turns
  const double* prev = src;
  double* bufs[2] = {w.q1.data(), w.q2.data()};
  for (int i = 1; i < stages; ++i) {
    double* next = bufs[(i - 1) % 2];
    stage(st, prev, in, src, prev, next, 0.0, w.sides);
    mass += share * boundary_mass(st, w.sides);
    prev = next;
  }
  // the last: u = u₀/s + (s − 1)/s · (u_{s−1} + L(u_{s−1})), in place (each cell reads only its own q)
  stage(st, prev, in, src, prev, q, 1.0 / double(stages), w.sides);
  mass += share * boundary_mass(st, w.sides);
  return mass;
}

}  // namespace

AdvectGeometry::AdvectGeometry(const GridShape& shape, const AdvectDomain& domain) : m(make_geometry(shape, domain)) {}

const GridShape& AdvectGeometry::shape() const { return m->s; }

double max_courant(const FaceVelocity& vel, const AdvectGeometry& geometry, double dt) {
  WG_CHECK_MSG(geometry.m != nullptr, "advect: a moved-from geometry");
  const Geometry& g = *geometry.m;
  check_velocity(vel, g.s, dt);
  const GridShape& s = g.s;
  const int nx = s.nx;
  const double area_dt = s.dx * s.dx * dt;
  std::vector<double> slab(size_t(s.nz), 0.0);
  parallel_for(size_t(s.nz), 1, [&](size_t k0, size_t k1) {
    // a row's fluxes: its x faces, its y faces below and above; a layer's z faces behind and
    // ahead. Each face's flux made once per slab, as the rows and layers pass it on.
    const size_t n = size_t(nx), layer = n * size_t(s.ny);
    std::vector<double> fx(n + 1), fyb(n), fyt(n), fzb(layer), fzt(layer);
    for (int j = 0; j < s.ny; ++j) g.z_fluxes(vel, area_dt, int(k0), j, &fzb[size_t(j) * n]);
    for (int k = int(k0); k < int(k1); ++k) {
      for (int j = 0; j < s.ny; ++j) g.z_fluxes(vel, area_dt, k + 1, j, &fzt[size_t(j) * n]);
      g.y_fluxes(vel, area_dt, 0, k, fyb.data());
      double m = 0.0;
      for (int j = 0; j < s.ny; ++j) {
        g.x_fluxes(vel, area_dt, j, k, fx.data());
        g.y_fluxes(vel, area_dt, j + 1, k, fyt.data());
        const size_t row = s.index(0, j, k);
        const double* zb = &fzb[size_t(j) * n];
        const double* zt = &fzt[size_t(j) * n];
        for (size_t i = 0; i < n; ++i) {
          if (!g.fluid(row + i)) continue;
          const double out = std::max(-fx[i], 0.0) + std::max(fx[i + 1], 0.0) + std::max(-fyb[i], 0.0) + std::max(fyt[i], 0.0) +
                             std::max(-zb[i], 0.0) + std::max(zt[i], 0.0);
          m = std::max(m, out * g.inv_mass[size_t(j)]);
        }
        fyb.swap(fyt);
      }
      fzb.swap(fzt);
      slab[size_t(k)] = m;
    }
  });
  return *std::max_element(slab.begin(), slab.end());
}

double max_courant(const FaceVelocity& vel, const AdvectDomain& domain, double dt) {
  return max_courant(vel, AdvectGeometry(vel.shape, domain), dt);
}

int advect_substeps(const FaceVelocity& vel, const AdvectDomain& domain, double dt) {
  const double c = max_courant(vel, domain, dt);
  return std::max(1, int(std::ceil(c / kAdvectCourantLimit)));
}

struct AdvectStep::Impl {
  std::shared_ptr<const Geometry> geometry;
  Setup st;
  int stages = 0;                   // 0: not set
  bool empty = false;               // dt = 0: nothing moves
  mutable std::vector<Work> slots;  // per slot, allocated at its first use
};

AdvectStep::AdvectStep(const AdvectGeometry& geometry, int slots) : m(std::make_unique<Impl>()) {
  WG_CHECK_MSG(slots >= 1, "advect: {} slots", slots);
  WG_CHECK_MSG(geometry.m != nullptr, "advect: a moved-from geometry");
  m->geometry = geometry.m;
  m->st.g = m->geometry.get();
  m->slots.resize(size_t(slots));
}

AdvectStep::AdvectStep(const FaceVelocity& vel, const AdvectDomain& domain, double dt, int stages, int slots)
    : AdvectStep(AdvectGeometry(vel.shape, domain), slots) {
  set(vel, dt, stages);
}

AdvectStep::~AdvectStep() = default;

void AdvectStep::set(const FaceVelocity& vel, double dt, int stages) {
  WG_CHECK_MSG(stages >= 2, "advect: {} stages", stages);
  check_velocity(vel, m->geometry->s, dt);
  m->stages = stages;
  m->empty = dt == 0.0;
  if (!m->empty) make_fluxes(m->st, vel, stages == 2 ? dt : dt / double(stages - 1));
}

double AdvectStep::run(const AdvectField& field, int slot) const {
  WG_CHECK_MSG(field.q != nullptr, "advect: a null field");
  WG_CHECK_MSG(m->stages >= 2, "advect: a step run before its velocity was set");
  if (m->empty) return 0.0;
  WG_CHECK_MSG(slot >= 0 && size_t(slot) < m->slots.size(), "advect: slot {} of {}", slot, m->slots.size());
  const Setup& st = m->st;
  const GridShape& s = st.g->s;
  Work& w = m->slots[size_t(slot)];
  // solid cells of the stage buffers are never written, so they stay the 0 they start with
  if (w.q1.empty()) {
    const size_t xs = st.g->px ? 0 : size_t(s.nz) * size_t(s.ny), zs = st.g->pz ? 0 : size_t(s.ny) * size_t(s.nx);
    w.sides = {std::vector<double>(xs), std::vector<double>(xs), std::vector<double>(zs), std::vector<double>(zs)};
    w.q1.assign(s.cells(), 0.0);
    w.clean.assign(st.g->solid ? s.cells() : 0, 0.0);
  }
  if (m->stages > 2 && w.q2.empty()) w.q2.assign(s.cells(), 0.0);
  return step(st, *field.q, field.inflow, m->stages, w);
}

namespace {

// `substeps` steps of SSP-RK(stages, 2) of dt / substeps each
std::vector<std::vector<double>> advect_steps(std::span<const AdvectField> fields, const FaceVelocity& vel, const AdvectDomain& domain,
                                              double dt, int substeps, int stages) {
  WG_CHECK_MSG(substeps >= 1, "advect: {} sub-steps", substeps);
  std::vector<std::vector<double>> mass(size_t(substeps), std::vector<double>(fields.size(), 0.0));
  const double h = dt / substeps;
  if (fields.empty() || h == 0.0) {
    WG_CHECK_MSG(stages >= 2, "advect: {} stages", stages);
    check_inputs(vel, domain, h);
    return mass;
  }
  const AdvectStep one(vel, domain, h, stages);
  for (int sub = 0; sub < substeps; ++sub)
    for (size_t f = 0; f < fields.size(); ++f) mass[size_t(sub)][f] = one.run(fields[f]);
  return mass;
}

}  // namespace

int advect_stages(const FaceVelocity& vel, const AdvectDomain& domain, double dt) {
  return ssp_stages(max_courant(vel, domain, dt));
}

std::vector<double> advect_ssp(std::span<const AdvectField> fields, const FaceVelocity& vel, const AdvectDomain& domain, double dt,
                               int stages) {
  return advect_steps(fields, vel, domain, dt, 1, stages)[0];
}

std::vector<std::vector<double>> advect_substepped(std::span<const AdvectField> fields, const FaceVelocity& vel,
                                                   const AdvectDomain& domain, double dt, int substeps) {
  return advect_steps(fields, vel, domain, dt, substeps, 2);
}

std::vector<double> advect(std::span<const AdvectField> fields, const FaceVelocity& vel, const AdvectDomain& domain,
                           double dt) {
  return advect_substepped(fields, vel, domain, dt, 1)[0];  // dt / 1 is dt exactly
}

double advect(ScalarField& q, const FaceVelocity& vel, const AdvectDomain& domain, double dt, const InflowValue& inflow) {
  const AdvectField one{&q, inflow};
  return advect(std::span<const AdvectField>(&one, 1), vel, domain, dt)[0];
}

double total_mass(const ScalarField& q, const AdvectDomain& domain) {
  const GridShape& s = q.shape;
  WG_CHECK_MSG(domain.base != nullptr && domain.base->rho_cell.size() == size_t(s.ny), "total_mass: base state needs rho_cell [ny]");
  WG_CHECK_MSG(domain.solid == nullptr || domain.solid->solid.size() == s.cells(), "total_mass: solid mask does not match the field");
  const uint8_t* solid = domain.solid ? domain.solid->solid.data() : nullptr;
  CompensatedSum sum;
  for (int k = 0; k < s.nz; ++k)
    for (int j = 0; j < s.ny; ++j) {
      const double m = domain.base->rho_cell[size_t(j)] * s.cell_volume();
      for (int i = 0; i < s.nx; ++i) {
        const size_t c = s.index(i, j, k);
        if (solid == nullptr || solid[c] == 0) sum.add(m * q.v[c]);
      }
    }
  return sum.value();
}

}  // namespace wg::sim
