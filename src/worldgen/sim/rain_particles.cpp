#include <worldgen/sim/rain_particles.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include <worldgen/core/rng.h>
#include <worldgen/sim/dynamics.h>
#include <worldgen/sim/thermo.h>

namespace wg::sim {

std::vector<RainDrop> rain_particles(const MoistState& s, const SolidMask& solid, const BaseState& base, const FaceVelocity* wind,
                                     Lateral lateral, uint64_t seed, double per_kg) {
  const GridShape& g = s.qr.shape;
  const double V = g.cell_volume(), rho_s = base.rho_cell[0];
  std::vector<RainDrop> out;
  const std::unique_ptr<VelocitySampler> sampler = wind ? std::make_unique<VelocitySampler>(*wind, lateral) : nullptr;
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const size_t c = g.index(i, j, k);
        const double qr = s.qr.v[c];
        if (solid.at(i, j, k) || !(qr > 0.0)) continue;
        const double rho = base.rho_cell[size_t(j)];
        Pcg32 rng(derive_seed(seed, uint64_t(c)));
        // the count: the expected value's integer part plus one with its fraction's probability
        const double expect = rho * qr * V * per_kg;
        int n = int(std::floor(expect));
        if (rng.next_double() < expect - n) ++n;
        if (n == 0) continue;
        // the cell's rain rate, mm/h (1 kg/m² of water is 1 mm)
        const double rate = rho * qr * rain_terminal_velocity(rho, qr, rho_s) * 3600.0;
        const double lambda = marshall_palmer_lambda(std::max(rate, 1e-6));
        for (int d = 0; d < n; ++d) {
          RainDrop drop;
          drop.position = g.origin + Vec3d(i + rng.next_double(), j + rng.next_double(), k + rng.next_double()) * g.dx;
          drop.diameter_mm = -std::log(1.0 - rng.next_double()) / lambda;  // exponential in D
          // v(D) fits drops above 0.11 mm; the smallest (drizzle) just drift with the air
          const double fall = std::max(drop_fall_speed(drop.diameter_mm), 0.0);
          drop.velocity = (sampler ? (*sampler)(drop.position) : Vec3d(0.0)) - Vec3d(0.0, fall, 0.0);
          out.push_back(drop);
        }
      }
  return out;
}

}  // namespace wg::sim
