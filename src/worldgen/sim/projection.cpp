#include <worldgen/sim/projection.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <mutex>
#include <stdexcept>
#include <tuple>
#include <utility>

#define OMPI_SKIP_MPICXX 1  // the C interface only
#include <HYPRE_struct_ls.h>
#include <mpi.h>
#ifdef WG_HAVE_OPENMP
#include <omp.h>
#endif

namespace wg::sim {

namespace {

// HYPRE runs on MPI: one process, one rank (MPI's singleton start, no launcher needed), and
// one OpenMP thread, so that its sums come in one order whatever the machine.
void ensure_hypre() {
  static std::once_flag once;
  std::call_once(once, [] {
    int up = 0;
    MPI_Initialized(&up);
    if (!up) {
      MPI_Init(nullptr, nullptr);
      std::atexit([] {
        int done = 0;
        MPI_Finalized(&done);
        if (!done) MPI_Finalize();
      });
    }
#ifdef WG_HAVE_OPENMP
    omp_set_num_threads(1);
#endif
    HYPRE_Init();
  });
}

// stencil entries: the cell, then its −x, +x, −y, +y, −z, +z neighbours
constexpr int kStencil[7][3] = {{0, 0, 0}, {-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};
// the entries a symmetric matrix stores: the cell and its − neighbours
constexpr int kLower[4] = {0, 1, 3, 5};

}  // namespace

struct PressureProjection::Impl {
  GridShape s;
  SolidMask solid;
  Lateral lateral;
  BaseState base;
  std::vector<int64_t> row;  // per cell: its unknown, −1 in solids
  int64_t n = 0;
  double tolerance = 1e-10;  // relative: ‖r‖₂ ≤ tolerance·‖b‖₂
  double absolute = 0.0;     // ‖r‖₂ ≤ absolute (same units as b), 0: none
  std::vector<double> psi;       // per unknown (fluid cell): the last solve's; empty before the first
  std::vector<double> psi_prev;  // the solve before that one's; empty before the second
  std::vector<int> component;          // per unknown: its connected body of air
  std::vector<int64_t> component_size;
  // per cell, bit e − 1 for each face `faces` visits (stencil entry e = −x, +x, −y, +y, −z,
  // +z): set once, so that the per-step loops read a byte instead of asking the solids and
  // the sides again (0 in solids); and the solid cells, in order
  std::vector<uint8_t> face_mask;
  std::vector<size_t> solid_cells;
  // per row (k·ny + j): every cell is air with all six faces in `faces` (the usual row), so
  // that the per-row loops run without the mask's branches (they vectorise)
  std::vector<uint8_t> open_row;
  std::vector<double> rhs, guess;  // project()'s b and x, per cell, kept between steps
  HYPRE_StructGrid grid = nullptr;
  HYPRE_StructStencil stencil = nullptr;
  HYPRE_StructMatrix A = nullptr;
  HYPRE_StructVector b = nullptr, x = nullptr;
  int lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};

  ~Impl() {
    release_solvers();
    if (x) HYPRE_StructVectorDestroy(x);
    if (b) HYPRE_StructVectorDestroy(b);
    if (A) HYPRE_StructMatrixDestroy(A);
    if (stencil) HYPRE_StructStencilDestroy(stencil);
    if (grid) HYPRE_StructGridDestroy(grid);
  }

  // PCG on A x = b from x's current value: multigrid-preconditioned (PFMG), or, where that
  // does not converge, diagonally scaled. The solvers and the multigrid hierarchy are set up
  // once (the matrix never changes) and reused by every step.
  HYPRE_StructSolver pcg[2] = {nullptr, nullptr}, pfmg = nullptr;

  void release_solvers() {
    for (auto& p : pcg)
      if (p) HYPRE_StructPCGDestroy(p), p = nullptr;
    if (pfmg) HYPRE_StructPFMGDestroy(pfmg), pfmg = nullptr;
  }

  std::pair<int, double> solve(bool multigrid) {
    HYPRE_StructSolver& solver = pcg[multigrid ? 0 : 1];
    if (!solver) {
      HYPRE_StructPCGCreate(MPI_COMM_WORLD, &solver);
      HYPRE_StructPCGSetTol(solver, tolerance);
      HYPRE_StructPCGSetAbsoluteTol(solver, absolute);
      HYPRE_StructPCGSetMaxIter(solver, multigrid ? 200 : 20000);
      HYPRE_StructPCGSetTwoNorm(solver, 1);
      HYPRE_StructPCGSetRelChange(solver, 0);
      if (multigrid) {
        HYPRE_StructPFMGCreate(MPI_COMM_WORLD, &pfmg);
        HYPRE_StructPFMGSetMaxIter(pfmg, 1);
        HYPRE_StructPFMGSetTol(pfmg, 0.0);
        HYPRE_StructPFMGSetZeroGuess(pfmg);
        HYPRE_StructPFMGSetRAPType(pfmg, 0);     // Galerkin coarse operators: solids and open faces stay right on every level
        HYPRE_StructPFMGSetRelaxType(pfmg, 1);   // weighted Jacobi (red-black Gauss–Seidel breaks down beside large solids)
        HYPRE_StructPFMGSetNumPreRelax(pfmg, 1);
        HYPRE_StructPFMGSetNumPostRelax(pfmg, 1);
        HYPRE_StructPCGSetPrecond(solver, HYPRE_StructPFMGSolve, HYPRE_StructPFMGSetup, pfmg);
      } else {
        HYPRE_StructPCGSetPrecond(solver, HYPRE_StructDiagScale, HYPRE_StructDiagScaleSetup, nullptr);
      }
      HYPRE_StructPCGSetup(solver, A, b, x);
    }
    HYPRE_StructPCGSolve(solver, A, b, x);
    HYPRE_Int it = 0;
    double res = 0.0;
    HYPRE_StructPCGGetNumIterations(solver, &it);
    HYPRE_StructPCGGetFinalRelativeResidualNorm(solver, &res);
    HYPRE_ClearAllErrors();  // a solve that stopped at its limit flags an error; the caller reads the residual
    return {int(it), res};
  }

  // HYPRE's test: ‖r‖ ≤ max(tolerance·‖b‖, absolute); res is ‖r‖ / ‖b‖
  bool met(double res, double b_norm) const { return res <= tolerance || res * b_norm <= absolute; }

  bool fluid(int i, int j, int k) const { return !solid.at(i, j, k); }

  // the neighbour across a lateral face: wraps when periodic, −1 outside when open
  int wrap(int i, int n_) const {
    if (i >= 0 && i < n_) return i;
    if (lateral == Lateral::Periodic) return (i + n_) % n_;
    return -1;
  }

  // a row (j, k)'s densities and face velocities, for net_outflow
  struct RowFaces {
    double rho_c, rho_lo, rho_hi;
    const double *ux, *vlo, *vhi, *wlo, *whi;
  };
  RowFaces row_faces(const FaceVelocity& u, int j, int k) const {
    return {base.rho_cell[size_t(j)], base.rho_face[size_t(j)], base.rho_face[size_t(j) + 1],
            u.u.data() + u.iu(0, j, k),      u.v.data() + u.iv(0, j, k),
            u.v.data() + u.iv(0, j + 1, k),  u.w.data() + u.iw(0, j, k),
            u.w.data() + u.iw(0, j, k + 1)};
  }
  // Σ_f ±ρ₀_f u_f over the faces of the row's fluid cell i in `faces`' order and arithmetic,
  // from its face mask
  static double net_outflow(const RowFaces& r, int i, uint8_t mask) {
    double d = 0.0;
    if (mask & 1u) d += -1.0 * r.rho_c * r.ux[i];
    if (mask & 2u) d += 1.0 * r.rho_c * r.ux[i + 1];
    if (mask & 4u) d += -1.0 * r.rho_lo * r.vlo[i];
    if (mask & 8u) d += 1.0 * r.rho_hi * r.vhi[i];
    if (mask & 16u) d += -1.0 * r.rho_c * r.wlo[i];
    if (mask & 32u) d += 1.0 * r.rho_c * r.whi[i];
    return d;
  }

  // the mask of a cell whose six faces are all in `faces` (net_outflow then folds its tests away)
  static constexpr uint8_t kAllFaces = 63u;
  bool open(int j, int k) const { return open_row[size_t(k) * size_t(s.ny) + size_t(j)] != 0; }

  // visits every face of fluid cell (i, j, k) that is not a wall or a solid's: f(neighbour
  // cell index or −1 for an open outside, ρ₀ of the face, the face's velocity in u (null when
  // u is), sign: +1 on the cell's + side, whether the neighbour is outside, the face's stencil
  // entry 1…6 = −x, +x, −y, +y, −z, +z); U is FaceVelocity or const FaceVelocity
  template <typename U, typename F>
  void faces(int i, int j, int k, U* u, F&& f) const {
    const auto at = [](auto* values, size_t slot) { return values ? values->data() + slot : nullptr; };
    // x faces
    for (int side = 0; side < 2; ++side) {
      const int fi = side ? i + 1 : i, ni = wrap(side ? i + 1 : i - 1, s.nx);
      const size_t slot = size_t((size_t(k) * size_t(s.ny) + size_t(j)) * size_t(s.nx + 1) + size_t(fi));
      const double sign = side ? 1.0 : -1.0;
      if (ni < 0) f(int64_t(-1), base.rho_cell[size_t(j)], at(u ? &u->u : nullptr, slot), sign, true, 1 + side);
      else if (fluid(ni, j, k)) f(int64_t(s.index(ni, j, k)), base.rho_cell[size_t(j)], at(u ? &u->u : nullptr, slot), sign, false, 1 + side);
    }
    // y faces: walls at the bottom and the top
    for (int side = 0; side < 2; ++side) {
      const int nj = side ? j + 1 : j - 1;
      if (nj < 0 || nj >= s.ny || !fluid(i, nj, k)) continue;
      const int fj = side ? j + 1 : j;
      const size_t slot = (size_t(k) * size_t(s.ny + 1) + size_t(fj)) * size_t(s.nx) + size_t(i);
      f(int64_t(s.index(i, nj, k)), base.rho_face[size_t(fj)], at(u ? &u->v : nullptr, slot), side ? 1.0 : -1.0, false, 3 + side);
    }
    // z faces
    for (int side = 0; side < 2; ++side) {
      const int fk = side ? k + 1 : k, nk = wrap(side ? k + 1 : k - 1, s.nz);
      const size_t slot = (size_t(fk) * size_t(s.ny) + size_t(j)) * size_t(s.nx) + size_t(i);
      const double sign = side ? 1.0 : -1.0;
      if (nk < 0) f(int64_t(-1), base.rho_cell[size_t(j)], at(u ? &u->w : nullptr, slot), sign, true, 5 + side);
      else if (fluid(i, j, nk)) f(int64_t(s.index(i, j, nk)), base.rho_cell[size_t(j)], at(u ? &u->w : nullptr, slot), sign, false, 5 + side);
    }
  }
};

PressureProjection::PressureProjection(const GridShape& shape, const SolidMask& solid, Lateral lateral, const BaseState& base,
                                       double tolerance, double divergence_tolerance)
    : m(std::make_unique<Impl>()) {
  m->s = shape;
  m->solid = solid;
  m->lateral = lateral;
  m->base = base;
  m->row.assign(shape.cells(), -1);
  for (int k = 0; k < shape.nz; ++k)
    for (int j = 0; j < shape.ny; ++j)
      for (int i = 0; i < shape.nx; ++i)
        if (m->fluid(i, j, k)) m->row[shape.index(i, j, k)] = m->n++;
  m->face_mask.assign(shape.cells(), 0);
  for (int k = 0; k < shape.nz; ++k)
    for (int j = 0; j < shape.ny; ++j)
      for (int i = 0; i < shape.nx; ++i) {
        const size_t c = shape.index(i, j, k);
        if (!m->fluid(i, j, k)) {
          m->solid_cells.push_back(c);
          continue;
        }
        m->faces(i, j, k, static_cast<const FaceVelocity*>(nullptr),
                 [&](int64_t, double, const double*, double, bool, int entry) { m->face_mask[c] |= uint8_t(1u << (entry - 1)); });
      }
  m->open_row.assign(size_t(shape.ny) * size_t(shape.nz), 0);
  for (int k = 0; k < shape.nz; ++k)
    for (int j = 0; j < shape.ny; ++j) {
      const uint8_t* f = m->face_mask.data() + shape.index(0, j, k);
      m->open_row[size_t(k) * size_t(shape.ny) + size_t(j)] = uint8_t(std::all_of(f, f + shape.nx, [](uint8_t v) { return v == Impl::kAllFaces; }));
    }
  m->tolerance = tolerance;
  if (divergence_tolerance > 0.0 && m->n > 0) {
    // ‖b‖₂ of a divergence δ (m/s) in every cell at the mean density
    double rho = 0.0;
    for (int j = 0; j < shape.ny; ++j) rho += base.rho_cell[size_t(j)] / shape.ny;
    m->absolute = divergence_tolerance * rho * std::sqrt(double(m->n));
  }
  ensure_hypre();
  const GridShape& g = shape;
  m->hi[0] = g.nx - 1, m->hi[1] = g.ny - 1, m->hi[2] = g.nz - 1;
  HYPRE_StructGridCreate(MPI_COMM_WORLD, 3, &m->grid);
  HYPRE_StructGridSetExtents(m->grid, m->lo, m->hi);
  // a one-cell periodic axis has no neighbours along it (the face joins the cell to itself)
  const bool per = lateral == Lateral::Periodic;
  int period[3] = {per && g.nx > 1 ? g.nx : 0, 0, per && g.nz > 1 ? g.nz : 0};
  HYPRE_StructGridSetPeriodic(m->grid, period);
  HYPRE_StructGridAssemble(m->grid);
  // the operator is symmetric: HYPRE keeps the cell and its −x, −y, −z entries only (the +
  // entries are their neighbours' −), so its products and relaxations read 4 numbers a cell
  // rather than 7 (decision 69)
  HYPRE_StructStencilCreate(3, 4, &m->stencil);
  for (int e = 0; e < 4; ++e) {
    const int* o = kStencil[kLower[e]];
    int off[3] = {o[0], o[1], o[2]};
    HYPRE_StructStencilSetElement(m->stencil, e, off);
  }
  HYPRE_StructMatrixCreate(MPI_COMM_WORLD, m->grid, m->stencil, &m->A);
  HYPRE_StructMatrixSetSymmetric(m->A, 1);
  HYPRE_StructMatrixInitialize(m->A);
  // the ρ₀-weighted 7-point operator: Σ_f ρ₀_f (ψ_c − ψ_nb) over the faces with a fluid
  // neighbour. A solid cell is coupled to no fluid cell either: its row is the same operator
  // among the solid cells, with ψ = 0 beyond its other faces (fluid, walls, open sides), so
  // the solids form blocks of their own that are nonsingular and whose solution is ψ = 0.
  // Identity rows would do the same, but they leave holes in the operator that the multigrid
  // coarsens badly: these rows save a tenth of the iterations on the front at 250 m.
  std::vector<double> values(7 * g.cells(), 0.0);
  const FaceVelocity* none = nullptr;  // the matrix needs the faces, not their velocities
  const auto solid_row = [&](int i, int j, int k, double* v) {
    const size_t self = g.index(i, j, k);
    const auto face = [&](int ni, int nj, int nk, int entry, double rho) {
      ni = m->wrap(ni, g.nx), nk = m->wrap(nk, g.nz);  // −1: an open side's outside
      const bool inside = ni >= 0 && nk >= 0 && nj >= 0 && nj < g.ny;
      if (inside && g.index(ni, nj, nk) == self) return;  // a one-cell periodic axis: the face joins the cell to itself
      v[0] += rho;
      if (inside && !m->fluid(ni, nj, nk)) v[entry] = -rho;
    };
    const double rc = base.rho_cell[size_t(j)];
    face(i - 1, j, k, 1, rc);
    face(i + 1, j, k, 2, rc);
    face(i, j - 1, k, 3, base.rho_face[size_t(j)]);
    face(i, j + 1, k, 4, base.rho_face[size_t(j) + 1]);
    face(i, j, k - 1, 5, rc);
    face(i, j, k + 1, 6, rc);
  };
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        double* v = &values[7 * g.index(i, j, k)];
        if (!m->fluid(i, j, k)) {
          solid_row(i, j, k, v);
          continue;
        }
        const int64_t self = int64_t(g.index(i, j, k));
        m->faces(i, j, k, none, [&](int64_t nb, double rho, const double*, double, bool outside, int entry) {
          if (outside || nb == self) return;  // open face (∂ψ/∂n = 0), or a one-cell periodic axis's face to itself
          v[entry] = -rho;
          v[0] += rho;
        });
      }
  // ψ is defined up to a constant on each connected body of air (terrain can close off a
  // pocket): per component, the right-hand side is made consistent (Σ b = 0), so that the
  // singular system has solutions and conjugate gradients finds one (a pinned cell instead
  // would make it nonsingular but slow the multigrid by a quarter); after each solve ψ's
  // mean over the body is taken out. A cell with no fluid neighbour (only walls, solids and
  // open faces) is an identity row and keeps its ψ = 0.
  m->component.assign(size_t(m->n), -1);
  std::vector<size_t> stack;
  for (size_t c0 = 0; c0 < g.cells(); ++c0) {
    const int64_t r0 = m->row[c0];
    if (r0 < 0 || m->component[size_t(r0)] >= 0) continue;
    const int id = int(m->component_size.size());
    m->component_size.push_back(0);
    if (double& d0 = values[7 * c0]; d0 == 0.0) d0 = 1.0;
    stack.assign(1, c0);
    m->component[size_t(r0)] = id;
    while (!stack.empty()) {
      const size_t c = stack.back();
      stack.pop_back();
      ++m->component_size.back();
      const int i = int(c % size_t(g.nx)), j = int(c / size_t(g.nx) % size_t(g.ny)), k = int(c / (size_t(g.nx) * size_t(g.ny)));
      m->faces(i, j, k, none, [&](int64_t nb, double, const double*, double, bool outside, int) {
        if (outside) return;
        if (const int64_t nr = m->row[size_t(nb)]; m->component[size_t(nr)] < 0) {
          m->component[size_t(nr)] = id;
          stack.push_back(size_t(nb));
        }
      });
    }
  }
  std::vector<double> lower(4 * g.cells());
  for (size_t c = 0; c < g.cells(); ++c)
    for (int e = 0; e < 4; ++e) lower[4 * c + size_t(e)] = values[7 * c + size_t(kLower[e])];
  int entries[4] = {0, 1, 2, 3};
  HYPRE_StructMatrixSetBoxValues(m->A, m->lo, m->hi, 4, entries, lower.data());
  HYPRE_StructMatrixAssemble(m->A);
  HYPRE_StructVectorCreate(MPI_COMM_WORLD, m->grid, &m->b);
  HYPRE_StructVectorCreate(MPI_COMM_WORLD, m->grid, &m->x);
  HYPRE_StructVectorInitialize(m->b);
  HYPRE_StructVectorInitialize(m->x);
}

PressureProjection::~PressureProjection() = default;

const std::vector<double>& PressureProjection::potential() const { return m->psi; }
const std::vector<double>& PressureProjection::previous_potential() const { return m->psi_prev; }

void PressureProjection::set_potential(const std::vector<double>& psi, const std::vector<double>& previous) {
  if ((!psi.empty() && int64_t(psi.size()) != int64_t(m->n)) || (!previous.empty() && int64_t(previous.size()) != int64_t(m->n)) ||
      (psi.empty() && !previous.empty()))
    throw std::invalid_argument("PressureProjection::set_potential: wrong size");
  m->psi = psi;
  m->psi_prev = previous;
}

void PressureProjection::apply_walls(FaceVelocity& u) const {
  const GridShape& s = m->s;
  for (int k = 0; k < s.nz; ++k)
    for (int i = 0; i < s.nx; ++i) {
      u.v[u.iv(i, 0, k)] = 0.0;
      u.v[u.iv(i, s.ny, k)] = 0.0;
    }
  // faces touching a solid
  for (const size_t c : m->solid_cells) {
    const int i = int(c % size_t(s.nx)), j = int(c / size_t(s.nx) % size_t(s.ny)), k = int(c / (size_t(s.nx) * size_t(s.ny)));
    u.u[u.iu(i, j, k)] = u.u[u.iu(i + 1, j, k)] = 0.0;
    u.v[u.iv(i, j, k)] = u.v[u.iv(i, j + 1, k)] = 0.0;
    u.w[u.iw(i, j, k)] = u.w[u.iw(i, j, k + 1)] = 0.0;
    if (m->lateral == Lateral::Periodic) {
      if (i == 0) u.u[u.iu(s.nx, j, k)] = 0.0;
      if (i == s.nx - 1) u.u[u.iu(0, j, k)] = 0.0;
      if (k == 0) u.w[u.iw(i, j, s.nz)] = 0.0;
      if (k == s.nz - 1) u.w[u.iw(i, j, 0)] = 0.0;
    }
  }
  // periodic: the two boundary faces are one
  if (m->lateral == Lateral::Periodic) {
    for (int k = 0; k < s.nz; ++k)
      for (int j = 0; j < s.ny; ++j) u.u[u.iu(s.nx, j, k)] = u.u[u.iu(0, j, k)];
    for (int j = 0; j < s.ny; ++j)
      for (int i = 0; i < s.nx; ++i) u.w[u.iw(i, j, s.nz)] = u.w[u.iw(i, j, 0)];
  }
}

double PressureProjection::max_divergence(const FaceVelocity& u) const {
  const GridShape& s = m->s;
  double worst = 0.0;
  for (int k = 0; k < s.nz; ++k)
    for (int j = 0; j < s.ny; ++j) {
      const Impl::RowFaces rf = m->row_faces(u, j, k);
      const size_t row = s.index(0, j, k);
      if (m->open(j, k)) {
        for (int i = 0; i < s.nx; ++i) worst = std::max(worst, std::fabs(Impl::net_outflow(rf, i, Impl::kAllFaces)) / rf.rho_c);
        continue;
      }
      for (int i = 0; i < s.nx; ++i) {
        if (m->row[row + size_t(i)] < 0) continue;
        const double d = Impl::net_outflow(rf, i, m->face_mask[row + size_t(i)]);
        worst = std::max(worst, std::fabs(d) / rf.rho_c);
      }
    }
  return worst;
}

void PressureProjection::balance_open_faces(FaceVelocity& u) const {
  if (m->lateral != Lateral::Open) return;
  const GridShape& s = m->s;
  // Σ over the open faces of the outward mass flux ±ρ₀ u (per unit area), in a fixed order
  double net = 0.0, out = 0.0, rho_sum = 0.0;
  const auto visit = [&](auto&& f) {
    for (int k = 0; k < s.nz; ++k)
      for (int j = 0; j < s.ny; ++j)
        for (int i = 0; i < s.nx; ++i) {
          if (i > 0 && i < s.nx - 1 && k > 0 && k < s.nz - 1) continue;
          if (m->solid.at(i, j, k)) continue;
          m->faces(i, j, k, &u, [&](int64_t, double rho, double* slot, double sign, bool outside, int) {
            if (outside) f(rho, slot, sign);
          });
        }
  };
  visit([&](double rho, double* slot, double sign) {
    const double flux = sign * rho * *slot;
    net += flux;
    if (flux > 0) out += flux;
    rho_sum += rho;
  });
  if (net == 0.0 || rho_sum == 0.0) return;
  if (out > 0.0 && out - net >= 0.0) {
    const double scale = (out - net) / out;  // the outflow shrinks (or grows) to what flows in
    visit([&](double rho, double* slot, double sign) {
      if (sign * rho * *slot > 0) *slot *= scale;
    });
  } else {
    visit([&](double, double* slot, double sign) { *slot -= sign * net / rho_sum; });
  }
}

ProjectionStats PressureProjection::project(FaceVelocity& u) {
  apply_walls(u);
  balance_open_faces(u);
  const GridShape& s = m->s;
  // the right-hand side and the guess in cell layout, kept from step to step: b's solid cells
  // are never written (0), x's hold the last solve's values there and start at 0 again
  std::vector<double>& b = m->rhs;
  std::vector<double>& x = m->guess;
  if (b.size() != s.cells()) b.assign(s.cells(), 0.0), x.assign(s.cells(), 0.0);
  for (const size_t c : m->solid_cells) x[c] = 0.0;
  const size_t bodies = m->component_size.size();
  const bool one = bodies == 1;  // one body of air (the usual case): no per-cell body to look up
  const int* body = m->component.data();
  const double* psi = m->psi.empty() ? nullptr : m->psi.data();
  const double* prev = m->psi_prev.empty() ? nullptr : m->psi_prev.data();
  std::vector<double> sums(bodies, 0.0), mean(bodies, 0.0);
  double sum0 = 0.0;
  for (int k = 0; k < s.nz; ++k)
    for (int j = 0; j < s.ny; ++j) {
      const Impl::RowFaces rf = m->row_faces(u, j, k);
      const size_t row = s.index(0, j, k);
      if (one && m->open(j, k)) {  // every cell an unknown, in order from the row's first
        const size_t r0 = size_t(m->row[row]);
        double* br = b.data() + row;
        double* xr = x.data() + row;
        for (int i = 0; i < s.nx; ++i) br[i] = -Impl::net_outflow(rf, i, Impl::kAllFaces);
        if (!psi) std::fill_n(xr, s.nx, 0.0);
        else if (!prev) std::copy_n(psi + r0, s.nx, xr);
        else
          for (int i = 0; i < s.nx; ++i) xr[i] = 2.0 * psi[r0 + size_t(i)] - prev[r0 + size_t(i)];
        for (int i = 0; i < s.nx; ++i) sum0 += br[i];
        continue;
      }
      for (int i = 0; i < s.nx; ++i) {
        const size_t c = row + size_t(i);
        const int64_t r = m->row[c];
        if (r < 0) continue;
        const double bc = -Impl::net_outflow(rf, i, m->face_mask[c]);
        b[c] = bc;
        // the warm start: ψ extrapolated linearly from the last two solves (ψ changes smoothly
        // from step to step; the error left is second order in Δt)
        x[c] = !psi ? 0.0 : !prev ? psi[size_t(r)] : 2.0 * psi[size_t(r)] - prev[size_t(r)];
        if (one) sum0 += bc;
        else sums[size_t(body[size_t(r)])] += bc;
      }
    }
  if (one) sums[0] = sum0;
  // consistent per body of air: its net outflow is 0 (closed, or balanced open faces) up to
  // round-off — or, for a pocket cut off from the open sides, exactly what it can be; ‖b‖₂
  // over the same cells in the same order
  for (size_t id = 0; id < bodies; ++id) mean[id] = sums[id] / double(m->component_size[id]);
  double b_norm = 0.0;
  for (size_t c = 0; c < b.size(); ++c)
    if (const int64_t r = m->row[c]; r >= 0) {
      b[c] -= mean[one ? 0 : size_t(body[size_t(r)])];
      b_norm += b[c] * b[c];
    }
  b_norm = std::sqrt(b_norm);
  HYPRE_StructVectorSetBoxValues(m->b, m->lo, m->hi, b.data());
  HYPRE_StructVectorSetBoxValues(m->x, m->lo, m->hi, x.data());
  HYPRE_StructVectorAssemble(m->b);
  HYPRE_StructVectorAssemble(m->x);
  ProjectionStats st;
  auto [it, res] = m->solve(true);
  st.iterations = it;
  if (!m->met(res, b_norm)) {
    HYPRE_StructVectorSetBoxValues(m->x, m->lo, m->hi, x.data());  // again from the warm start
    HYPRE_StructVectorAssemble(m->x);
    std::tie(it, res) = m->solve(false);
    st.iterations += it;
  }
  st.residual = res;
  st.converged = m->met(res, b_norm);
  HYPRE_StructVectorGetBoxValues(m->x, m->lo, m->hi, x.data());
  m->psi_prev.swap(m->psi);
  m->psi.resize(size_t(m->n));
  // the gauge: ψ's mean over each body of air is 0 (the solve leaves it free)
  std::fill(sums.begin(), sums.end(), 0.0);
  sum0 = 0.0;
  for (size_t c = 0; c < x.size(); ++c)
    if (const int64_t r = m->row[c]; r >= 0) {
      if (one) sum0 += x[c];
      else sums[size_t(body[size_t(r)])] += x[c];
    }
  if (one) sums[0] = sum0;
  for (size_t id = 0; id < bodies; ++id) mean[id] = sums[id] / double(m->component_size[id]);
  double* psi_out = m->psi.data();
  for (size_t c = 0; c < x.size(); ++c)
    if (const int64_t r = m->row[c]; r >= 0) psi_out[r] = x[c] - mean[one ? 0 : size_t(body[size_t(r)])];
  // u_f ← u_f − (ψ_+ − ψ_−) on every inner face, once (from its − cell); open faces keep
  // their (balanced) flow
  // (the + faces of the mask; the neighbour across +x / +z as wrap() gives it, −1 for an
  // open side's outside)
  const auto psi_at = [&](int i, int j, int k) { return m->psi[size_t(m->row[s.index(i, j, k)])]; };
  for (int k = 0; k < s.nz; ++k)
    for (int j = 0; j < s.ny; ++j) {
      double* ux = u.u.data() + u.iu(0, j, k);
      double* vhi = u.v.data() + u.iv(0, j + 1, k);
      double* whi = u.w.data() + u.iw(0, j, k + 1);
      const int nk = m->wrap(k + 1, s.nz);
      for (int i = 0; i < s.nx; ++i) {
        const size_t c = s.index(i, j, k);
        const int64_t r = m->row[c];
        if (r < 0) continue;
        const double pc = m->psi[size_t(r)];
        const uint8_t mask = m->face_mask[c];
        if (const int ni = m->wrap(i + 1, s.nx); (mask & 2u) && ni >= 0) ux[i + 1] -= psi_at(ni, j, k) - pc;
        if (mask & 8u) vhi[i] -= psi_at(i, j + 1, k) - pc;
        if ((mask & 32u) && nk >= 0) whi[i] -= psi_at(i, j, nk) - pc;
      }
    }
  // periodic: the wrapped boundary faces were updated through their − cell (i = nx − 1 / k = nz − 1)
  if (m->lateral == Lateral::Periodic) {
    for (int k = 0; k < s.nz; ++k)
      for (int j = 0; j < s.ny; ++j) u.u[u.iu(0, j, k)] = u.u[u.iu(s.nx, j, k)];
    for (int j = 0; j < s.ny; ++j)
      for (int i = 0; i < s.nx; ++i) u.w[u.iw(i, j, 0)] = u.w[u.iw(i, j, s.nz)];
  }
  st.max_divergence = max_divergence(u);
  return st;
}

}  // namespace wg::sim
