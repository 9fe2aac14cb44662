// worldgen.noise: Perlin noise (SPEC §2) and the fractal sums (SPEC §3) over numpy arrays —
// one call per array, the interpreter released while the library runs, in parallel.
#include "common.h"

#include <cmath>

#include <fmt/format.h>

#include <worldgen/core/param_error.h>
#include <worldgen/core/parallel.h>
#include <worldgen/noise/fractal.h>
#include <worldgen/noise/perlin.h>

namespace wgpy {

namespace {

wg::noise::FractalKind kind_of(const std::string& name) {
  wg::noise::FractalKind k;
  if (!wg::noise::parse_fractal_kind(name, k))
    throw wg::ParamError("function", fmt::format("must be \"fbm\", \"multifractal\", \"hybrid_multifractal\", \"ridged\" or \"hetero\", got \"{}\"", name));
  return k;
}

}  // namespace

void bind_noise(nb::module_& m) {
  using wg::noise::FractalParams;
  using wg::noise::Perlin;

  m.def(
      "perlin3",
      [](const In<float>& x, const In<float>& y, const In<float>& z, uint64_t seed) {
        const Perlin perlin(seed);
        return map_points<float, float>("perlin3", {&x, &y, &z}, [&](const auto& p, float* out, size_t a, size_t b) {
          perlin.noise3(p[0] + a, p[1] + a, p[2] + a, out + a, b - a);
        });
      },
      nb::arg("x"), nb::arg("y"), nb::arg("z"), nb::arg("seed") = 0,
      "Improved Perlin noise at (x, y, z), float32 arrays of one shape, through the library's batched (SIMD) path. "
      "Seed 0 is Perlin's own table.");
  m.def(
      "perlin3",
      [](const In<double>& x, const In<double>& y, const In<double>& z, uint64_t seed) {
        const Perlin perlin(seed);
        return map_points<double, double>("perlin3", {&x, &y, &z}, [&](const auto& p, double* out, size_t a, size_t b) {
          for (size_t i = a; i < b; ++i) out[i] = perlin.noise3(p[0][i], p[1][i], p[2][i]);
        });
      },
      nb::arg("x"), nb::arg("y"), nb::arg("z"), nb::arg("seed") = 0, "The same in double precision (SPEC §2's test vectors).");
  m.def(
      "perlin2",
      [](const In<float>& x, const In<float>& y, uint64_t seed) {
        const Perlin perlin(seed);
        return map_points<float, float>("perlin2", {&x, &y}, [&](const auto& p, float* out, size_t a, size_t b) {
          perlin.noise2(p[0] + a, p[1] + a, out + a, b - a);
        });
      },
      nb::arg("x"), nb::arg("y"), nb::arg("seed") = 0, "2D improved Perlin noise, float32.");
  m.def(
      "perlin2",
      [](const In<double>& x, const In<double>& y, uint64_t seed) {
        const Perlin perlin(seed);
        return map_points<double, double>("perlin2", {&x, &y}, [&](const auto& p, double* out, size_t a, size_t b) {
          for (size_t i = a; i < b; ++i) out[i] = perlin.noise2(p[0][i], p[1][i]);
        });
      },
      nb::arg("x"), nb::arg("y"), nb::arg("seed") = 0, "2D improved Perlin noise, double precision.");
  m.def(
      "turbulence",
      [](const In<float>& x, const In<float>& y, const In<float>& z, int octaves, uint64_t seed) {
        wg::require_range("octaves", octaves, 1, 16);
        const Perlin perlin(seed);
        return map_points<float, float>("turbulence", {&x, &y, &z}, [&](const auto& p, float* out, size_t a, size_t b) {
          for (size_t i = a; i < b; ++i) out[i] = wg::noise::turbulence(perlin, wg::Vec3f(p[0][i], p[1][i], p[2][i]), octaves);
        });
      },
      nb::arg("x"), nb::arg("y"), nb::arg("z"), nb::arg("octaves") = 6, nb::arg("seed") = 0,
      "Perlin's 1985 turbulence: Σ |noise(p·2^i)| / 2^i.");

  m.def("simd_target", &wg::noise::simd_target, "The SIMD target the batched kernels run on (chosen at run time; WG_SIMD limits it).");
  m.def(
      "perlin3_grid",
      [](const wg::Vec3f& origin, const wg::Vec3f& step, const wg::Vec3i& shape, uint64_t seed) {
        if (shape.x < 1 || shape.y < 1 || shape.z < 1) throw nb::value_error("perlin3_grid: shape must be positive (nx, ny, nz)");
        const Perlin perlin(seed);
        std::vector<float> out(size_t(shape.x) * size_t(shape.y) * size_t(shape.z));
        {
          nb::gil_scoped_release release;
          const size_t slab = size_t(shape.x) * size_t(shape.y);
          wg::parallel_for(size_t(shape.z), 1, [&](size_t k0, size_t k1) {
            for (size_t k = k0; k < k1; ++k)
              perlin.noise3_grid(wg::Vec3f(origin.x, origin.y, std::fma(float(k), step.z, origin.z)), step, shape.x, shape.y, 1,
                                 out.data() + k * slab);
          });
        }
        return to_numpy(std::move(out), {size_t(shape.z), size_t(shape.y), size_t(shape.x)});
      },
      nb::arg("origin"), nb::arg("step"), nb::arg("shape"), nb::arg("seed") = 0,
      "Noise over a uniform grid, one call: out[k, j, i] = noise3(origin + (i, j, k)·step), shape (nx, ny, nz) → array (nz, ny, nx). "
      "Rows through the lattice-coherent kernel (to ~1e-6 of perlin3).");
  m.def(
      "fractal3_grid",
      [](const FractalParams& params, const wg::Vec3f& origin, const wg::Vec3f& step, const wg::Vec3i& shape, uint64_t seed) {
        params.validate();
        if (shape.x < 1 || shape.y < 1 || shape.z < 1) throw nb::value_error("fractal3_grid: shape must be positive (nx, ny, nz)");
        const wg::noise::Fractal f(params, seed);
        std::vector<float> out(size_t(shape.x) * size_t(shape.y) * size_t(shape.z));
        {
          nb::gil_scoped_release release;
          const size_t slab = size_t(shape.x) * size_t(shape.y);
          wg::parallel_for(size_t(shape.z), 1, [&](size_t k0, size_t k1) {
            for (size_t k = k0; k < k1; ++k)
              f.grid3(wg::Vec3f(origin.x, origin.y, std::fma(float(k), step.z, origin.z)), step, shape.x, shape.y, 1, out.data() + k * slab);
          });
        }
        return to_numpy(std::move(out), {size_t(shape.z), size_t(shape.y), size_t(shape.x)});
      },
      nb::arg("params"), nb::arg("origin"), nb::arg("step"), nb::arg("shape"), nb::arg("seed") = 0,
      "The fractal over a uniform grid (world coordinates before params.frequency), one call → array (nz, ny, nx).");

  nb::class_<FractalParams>(m, "FractalParams", "Parameters of the fractal functions; the scene keys of a `fbm`/`detail` table.")
      .def(nb::init<>())
      .def_prop_rw(
          "function", [](const FractalParams& p) { return std::string(wg::noise::fractal_kind_name(p.kind)); },
          [](FractalParams& p, const std::string& name) { p.kind = kind_of(name); },
          "\"fbm\", \"multifractal\", \"hybrid_multifractal\", \"ridged\" or \"hetero\"")
      .def_rw("octaves", &FractalParams::octaves, "count, [1, 16]")
      .def_rw("lacunarity", &FractalParams::lacunarity, "λ, [1.01, 8]")
      .def_rw("H", &FractalParams::H, "spectral exponent of the default weights, [0, 2]")
      .def_rw("offset", &FractalParams::offset, "multifractal offset, [0, 4]")
      .def_rw("gain", &FractalParams::gain, "ridged multifractal feedback, [0, 8]")
      .def_rw("frequency", &FractalParams::frequency, "base frequency, 1/m, (0, 1e3]")
      .def_rw("weights", &FractalParams::weights, "the limiting-factor table w_i in [0, 1]; empty: λ^(−H·i)")
      .def("validate", &FractalParams::validate, "Raises InputError naming the key of a value out of range.")
      .def("__repr__", [](const FractalParams& p) {
        return fmt::format("FractalParams(function='{}', octaves={}, lacunarity={}, H={}, offset={}, gain={}, frequency={})",
                           wg::noise::fractal_kind_name(p.kind), p.octaves, p.lacunarity, p.H, p.offset, p.gain, p.frequency);
      });

  m.def(
      "fractal3",
      [](const FractalParams& params, const In<float>& x, const In<float>& y, const In<float>& z, uint64_t seed,
         std::optional<In<float>> g) {
        params.validate();
        const wg::noise::Fractal f(params, seed);
        if (g && shape_of(*g) != shape_of(x)) throw nb::value_error("fractal3: g must have the coordinates' shape");
        const float* gp = g ? g->data() : nullptr;
        return map_points<float, float>("fractal3", {&x, &y, &z}, [&](const auto& p, float* out, size_t a, size_t b) {
          f.eval3(p[0] + a, p[1] + a, p[2] + a, gp ? gp + a : nullptr, out + a, b - a);
        });
      },
      nb::arg("params"), nb::arg("x"), nb::arg("y"), nb::arg("z"), nb::arg("seed") = 0, nb::arg("g") = nb::none(),
      "The fractal of `params` at (x, y, z)·frequency (float32 arrays); `g` the paper's steepness term per point.");
  m.def(
      "fractal2",
      [](const FractalParams& params, const In<float>& x, const In<float>& y, uint64_t seed, std::optional<In<float>> g) {
        params.validate();
        const wg::noise::Fractal f(params, seed);
        if (g && shape_of(*g) != shape_of(x)) throw nb::value_error("fractal2: g must have the coordinates' shape");
        const float* gp = g ? g->data() : nullptr;
        return map_points<float, float>("fractal2", {&x, &y}, [&](const auto& p, float* out, size_t a, size_t b) {
          f.eval2(p[0] + a, p[1] + a, gp ? gp + a : nullptr, out + a, b - a);
        });
      },
      nb::arg("params"), nb::arg("x"), nb::arg("y"), nb::arg("seed") = 0, nb::arg("g") = nb::none(), "2D fractal, float32.");
}

}  // namespace wgpy
