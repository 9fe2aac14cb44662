// Noise throughput over a grid of sample points (1 and 2 threads), beside libnoise measured
// in the same run. FastNoiseLite is measured by bench/noise_peers.py; bench/run_noise.sh runs
// both. Figures: samples per second (items_per_second), per benchmark thread.
#include <benchmark/benchmark.h>

#include <noise.h>  // libnoise

#include <vector>

#include <worldgen/noise/fractal.h>
#include <worldgen/noise/perlin.h>

namespace {

// 64³ points with a spacing that never lands on the lattice (0.137 cells)
struct Grid {
  std::vector<float> x, y, z;
  Grid() {
    constexpr int n = 64;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k) {
          x.push_back(0.137f * i + 0.01f);
          y.push_back(0.137f * j + 0.02f);
          z.push_back(0.137f * k + 0.03f);
        }
  }
  size_t size() const { return x.size(); }
};

const Grid& grid() {
  static const Grid g;
  return g;
}

void BM_Perlin3D(benchmark::State& state) {
  const Grid& g = grid();
  const wg::noise::Perlin p(1);
  std::vector<float> out(g.size());
  for (auto _ : state) {
    p.noise3(g.x.data(), g.y.data(), g.z.data(), out.data(), g.size());
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(g.size()));
}
BENCHMARK(BM_Perlin3D)->Threads(1)->Threads(2)->UseRealTime();

void BM_Fbm6(benchmark::State& state) {
  const Grid& g = grid();
  const wg::noise::Fractal f({.kind = wg::noise::FractalKind::Fbm, .octaves = 6}, 1);
  std::vector<float> out(g.size());
  for (auto _ : state) {
    f.eval3(g.x.data(), g.y.data(), g.z.data(), nullptr, out.data(), g.size());
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(g.size()));
}
BENCHMARK(BM_Fbm6)->Threads(1)->Threads(2)->UseRealTime();

void BM_HybridMultifractal6_2D(benchmark::State& state) {
  const Grid& g = grid();
  const wg::noise::Fractal f({.kind = wg::noise::FractalKind::HybridMultifractal, .octaves = 6}, 1);
  std::vector<float> out(g.size());
  for (auto _ : state) {
    f.eval2(g.x.data(), g.z.data(), nullptr, out.data(), g.size());
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(g.size()));
}
BENCHMARK(BM_HybridMultifractal6_2D)->Threads(1)->UseRealTime();

// FastNoise2's GenUniformGrid3D work: a 256³ uniform grid at frequency 0.03, float output,
// one call per grid (its figures: Perlin 254 M samples/s, fBm 6 octaves 41.4 M on this
// machine's AVX-512, one thread). Ours through the row kernels; the same grid through the
// point-wise batch for comparison. The SIMD target in the label.
constexpr int kGrid = 256;
constexpr float kFrequency = 0.03f;

void BM_GridPerlin256(benchmark::State& state) {
  const wg::noise::Perlin p(1337);
  std::vector<float> out(size_t(kGrid) * kGrid * kGrid);
  for (auto _ : state) {
    p.noise3_grid(wg::Vec3f(0.0f), wg::Vec3f(kFrequency), kGrid, kGrid, kGrid, out.data());
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(out.size()));
  state.SetLabel(wg::noise::simd_target());
}
BENCHMARK(BM_GridPerlin256)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_GridFbm6_256(benchmark::State& state) {
  wg::noise::FractalParams fp;  // fBm: lacunarity 2, gain 0.5 (H = 1), as FastNoise2's FBm
  fp.octaves = 6;
  fp.frequency = kFrequency;
  const wg::noise::Fractal f(fp, 1337);
  std::vector<float> out(size_t(kGrid) * kGrid * kGrid);
  for (auto _ : state) {
    f.grid3(wg::Vec3f(0.0f), wg::Vec3f(1.0f), kGrid, kGrid, kGrid, out.data());
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(out.size()));
  state.SetLabel(wg::noise::simd_target());
}
BENCHMARK(BM_GridFbm6_256)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_GridPerlin256_pointwise(benchmark::State& state) {
  const wg::noise::Perlin p(1337);
  const size_t n = size_t(kGrid) * kGrid;  // one z-slab of points per call (the grid's coordinates)
  std::vector<float> x(n), y(n), z(n), out(n);
  for (auto _ : state) {
    for (int k = 0; k < kGrid; ++k) {
      for (int j = 0; j < kGrid; ++j)
        for (int i = 0; i < kGrid; ++i) {
          const size_t c = size_t(j) * kGrid + size_t(i);
          x[c] = float(i) * kFrequency, y[c] = float(j) * kFrequency, z[c] = float(k) * kFrequency;
        }
      p.noise3(x.data(), y.data(), z.data(), out.data(), n);
      benchmark::DoNotOptimize(out.data());
    }
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(n) * kGrid);
  state.SetLabel(wg::noise::simd_target());
}
BENCHMARK(BM_GridPerlin256_pointwise)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_libnoise_Grid256(benchmark::State& state) {
  std::vector<double> out(size_t(kGrid) * kGrid);
  for (auto _ : state) {
    for (int k = 0; k < kGrid; ++k) {
      for (int j = 0; j < kGrid; ++j)
        for (int i = 0; i < kGrid; ++i)
          out[size_t(j) * kGrid + size_t(i)] =
              noise::GradientCoherentNoise3D(i * kFrequency, j * kFrequency, k * kFrequency, 1337, noise::QUALITY_STD);
      benchmark::DoNotOptimize(out.data());
    }
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(out.size()) * kGrid);
}
BENCHMARK(BM_libnoise_Grid256)->Unit(benchmark::kMillisecond)->UseRealTime();

// libnoise: its gradient coherent noise (the Perlin core, standard quality) and Perlin fBm
void BM_libnoise_Gradient3D(benchmark::State& state) {
  const Grid& g = grid();
  std::vector<double> out(g.size());
  for (auto _ : state) {
    for (size_t i = 0; i < g.size(); ++i)
      out[i] = noise::GradientCoherentNoise3D(g.x[i], g.y[i], g.z[i], 1, noise::QUALITY_STD);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(g.size()));
}
BENCHMARK(BM_libnoise_Gradient3D)->Threads(1)->Threads(2)->UseRealTime();

void BM_libnoise_Perlin6(benchmark::State& state) {
  const Grid& g = grid();
  noise::module::Perlin perlin;
  perlin.SetOctaveCount(6);
  perlin.SetNoiseQuality(noise::QUALITY_STD);
  std::vector<double> out(g.size());
  for (auto _ : state) {
    for (size_t i = 0; i < g.size(); ++i) out[i] = perlin.GetValue(g.x[i], g.y[i], g.z[i]);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(g.size()));
}
BENCHMARK(BM_libnoise_Perlin6)->Threads(1)->Threads(2)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
