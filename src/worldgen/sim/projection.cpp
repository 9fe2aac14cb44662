#include <worldgen/sim/projection.h>

#include <stdexcept>

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCore>

#include <algorithm>
#include <cmath>

namespace wg::sim {

struct PressureProjection::Impl {
  GridShape s;
  SolidMask solid;
  Lateral lateral;
  BaseState base;
  std::vector<int64_t> row;  // per cell: its unknown, −1 in solids
  int64_t n = 0;
  bool singular = false;     // ψ defined up to a constant (every boundary fixes its flux)
  Eigen::SparseMatrix<double> A;
  Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper, Eigen::DiagonalPreconditioner<double>> cg;
  Eigen::VectorXd psi;

  bool fluid(int i, int j, int k) const { return !solid.at(i, j, k); }

  // the neighbour across a lateral face: wraps when periodic, −1 outside when open
  int wrap(int i, int n_) const {
    if (i >= 0 && i < n_) return i;
    if (lateral == Lateral::Periodic) return (i + n_) % n_;
    return -1;
  }

  // visits every face of fluid cell (i, j, k): f(neighbour cell index or −1 for an open
  // outside, ρ₀ of the face, the face's velocity in u (null when u is), sign: +1 on the
  // cell's + side, whether the neighbour is outside); U is FaceVelocity or const FaceVelocity
  template <typename U, typename F>
  void faces(int i, int j, int k, U* u, F&& f) const {
    const auto at = [](auto* values, size_t slot) { return values ? values->data() + slot : nullptr; };
    // x faces
    for (int side = 0; side < 2; ++side) {
      const int fi = side ? i + 1 : i, ni = wrap(side ? i + 1 : i - 1, s.nx);
      const size_t slot = size_t((size_t(k) * size_t(s.ny) + size_t(j)) * size_t(s.nx + 1) + size_t(fi));
      const double sign = side ? 1.0 : -1.0;
      if (ni < 0) f(int64_t(-1), base.rho_cell[size_t(j)], at(u ? &u->u : nullptr, slot), sign, true);
      else if (fluid(ni, j, k)) f(int64_t(s.index(ni, j, k)), base.rho_cell[size_t(j)], at(u ? &u->u : nullptr, slot), sign, false);
    }
    // y faces: walls at the bottom and the top
    for (int side = 0; side < 2; ++side) {
      const int nj = side ? j + 1 : j - 1;
      if (nj < 0 || nj >= s.ny || !fluid(i, nj, k)) continue;
      const int fj = side ? j + 1 : j;
      const size_t slot = (size_t(k) * size_t(s.ny + 1) + size_t(fj)) * size_t(s.nx) + size_t(i);
      f(int64_t(s.index(i, nj, k)), base.rho_face[size_t(fj)], at(u ? &u->v : nullptr, slot), side ? 1.0 : -1.0, false);
    }
    // z faces
    for (int side = 0; side < 2; ++side) {
      const int fk = side ? k + 1 : k, nk = wrap(side ? k + 1 : k - 1, s.nz);
      const size_t slot = (size_t(fk) * size_t(s.ny) + size_t(j)) * size_t(s.nx) + size_t(i);
      const double sign = side ? 1.0 : -1.0;
      if (nk < 0) f(int64_t(-1), base.rho_cell[size_t(j)], at(u ? &u->w : nullptr, slot), sign, true);
      else if (fluid(i, j, nk)) f(int64_t(s.index(i, j, nk)), base.rho_cell[size_t(j)], at(u ? &u->w : nullptr, slot), sign, false);
    }
  }
};

PressureProjection::PressureProjection(const GridShape& shape, const SolidMask& solid, Lateral lateral, const BaseState& base,
                                       double tolerance)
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
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(size_t(m->n) * 7);
  const FaceVelocity* none = nullptr;  // the matrix needs the faces, not their velocities
  for (int k = 0; k < shape.nz; ++k)
    for (int j = 0; j < shape.ny; ++j)
      for (int i = 0; i < shape.nx; ++i) {
        const int64_t r = m->row[shape.index(i, j, k)];
        if (r < 0) continue;
        double diag = 0.0;
        m->faces(i, j, k, none, [&](int64_t nb, double rho, const double*, double, bool outside) {
          if (outside) {
            // ∂ψ/∂n = 0: the open face's flow is given (inflow, or outflow from inside)
          } else {
            diag += rho;
            const int64_t c = m->row[size_t(nb)];
            if (c != r) t.emplace_back(r, c, -rho);
            else diag -= rho;  // a one-cell periodic axis: the face connects the cell to itself
          }
        });
        t.emplace_back(r, r, diag);
      }
  m->singular = true;  // walls and open faces alike fix the flux: ψ is defined up to a constant
  m->A.resize(m->n, m->n);
  m->A.setFromTriplets(t.begin(), t.end());
  // a closed system is singular (constants): pin the first unknown's level by a tiny shift
  // of its diagonal, which changes ψ by a constant only (the velocities not at all)
  if (m->singular && m->n > 0) m->A.coeffRef(0, 0) += 1e-12 * m->A.coeff(0, 0) + 1e-300;
  m->cg.setTolerance(tolerance);
  m->cg.setMaxIterations(10000);
  m->cg.compute(m->A);
  m->psi = Eigen::VectorXd::Zero(m->n);
}

PressureProjection::~PressureProjection() = default;

std::vector<double> PressureProjection::potential() const { return {m->psi.data(), m->psi.data() + m->psi.size()}; }

void PressureProjection::set_potential(const std::vector<double>& psi) {
  if (int64_t(psi.size()) != int64_t(m->n)) throw std::invalid_argument("PressureProjection::set_potential: wrong size");
  m->psi = Eigen::Map<const Eigen::VectorXd>(psi.data(), Eigen::Index(psi.size()));
}

void PressureProjection::apply_walls(FaceVelocity& u) const {
  const GridShape& s = m->s;
  for (int k = 0; k < s.nz; ++k)
    for (int i = 0; i < s.nx; ++i) {
      u.v[u.iv(i, 0, k)] = 0.0;
      u.v[u.iv(i, s.ny, k)] = 0.0;
    }
  // faces touching a solid
  for (int k = 0; k < s.nz; ++k)
    for (int j = 0; j < s.ny; ++j)
      for (int i = 0; i < s.nx; ++i) {
        if (!m->solid.at(i, j, k)) continue;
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
    for (int j = 0; j < s.ny; ++j)
      for (int i = 0; i < s.nx; ++i) {
        if (m->solid.at(i, j, k)) continue;
        double d = 0.0;
        m->faces(i, j, k, &u, [&](int64_t, double rho, const double* slot, double sign, bool) { d += sign * rho * *slot; });
        worst = std::max(worst, std::fabs(d) / m->base.rho_cell[size_t(j)]);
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
          m->faces(i, j, k, &u, [&](int64_t, double rho, double* slot, double sign, bool outside) {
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
  Eigen::VectorXd b(m->n);
  for (int k = 0; k < s.nz; ++k)
    for (int j = 0; j < s.ny; ++j)
      for (int i = 0; i < s.nx; ++i) {
        const int64_t r = m->row[s.index(i, j, k)];
        if (r < 0) continue;
        double d = 0.0;
        m->faces(i, j, k, &u, [&](int64_t, double rho, double* slot, double sign, bool) { d += sign * rho * *slot; });
        b[r] = -d;
      }
  if (m->singular && m->n > 0) b.array() -= b.mean();  // consistent: the net outflow is 0 (closed, or balanced open faces)
  m->psi = m->cg.solveWithGuess(b, m->psi);
  ProjectionStats st;
  st.iterations = int(m->cg.iterations());
  st.residual = m->cg.error();
  st.converged = m->cg.info() == Eigen::Success;
  // u_f ← u_f − (ψ_+ − ψ_−) on every inner face, once (from its − cell); open faces keep
  // their (balanced) flow
  const auto psi_at = [&](int64_t cell) { return cell < 0 ? 0.0 : m->psi[m->row[size_t(cell)]]; };
  for (int k = 0; k < s.nz; ++k)
    for (int j = 0; j < s.ny; ++j)
      for (int i = 0; i < s.nx; ++i) {
        const int64_t r = m->row[s.index(i, j, k)];
        if (r < 0) continue;
        const double pc = m->psi[r];
        m->faces(i, j, k, &u, [&](int64_t nb, double, double* slot, double sign, bool outside) {
          if (sign > 0 && !outside) *slot -= psi_at(nb) - pc;  // each inner face from its − cell; open faces keep their flow
        });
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
