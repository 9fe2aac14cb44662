// Bake throughput per volume kind: lattice voxels per second (items_per_second), the active
// voxels stored and the bytes they take, for one thread and all threads (real time).
#include <benchmark/benchmark.h>

#include <worldgen/core/parallel.h>
#include <worldgen/model/cloud_layer.h>
#include <worldgen/model/constant.h>
#include <worldgen/model/cumulus.h>
#include <worldgen/model/terrain.h>
#include <worldgen/io/vdb_io.h>
#include <worldgen/volume/vdb_field.h>
#include <worldgen/volume/volume.h>

#include <filesystem>

namespace {

using namespace wg;

model::HeightMap bench_map() {
  model::HeightMap m;
  m.width = m.height = 256;
  m.metres = true;
  for (int j = 0; j < 256; ++j)
    for (int i = 0; i < 256; ++i) m.texels.push_back(float(200.0 * (1 + std::sin(0.05 * i) * std::cos(0.04 * j))));
  return m;
}

void run(benchmark::State& state, const model::Field& f, const Box3d& box, double voxel) {
  ThreadLimit limit(int(state.range(0)));
  const auto l = volume::Lattice::fit(box, voxel);
  volume::BakeStats stats;
  for (auto _ : state) stats = volume::bake(f, l, {}, {"bench", {}})->stats();
  const uint64_t active = stats.active_voxels;
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(l.voxel_count()));
  state.counters["active_voxels"] = double(active);
  // the baked grids' memory (density and the 16-bit class codes, with all tree nodes) per
  // voxel stored in a leaf, and per active voxel (tiles count their voxels but cost a value)
  state.counters["bytes_per_leaf_voxel"] = stats.leaf_nodes ? double(stats.memory_bytes) / double(stats.leaf_nodes * 512) : 0.0;
  state.counters["bytes_per_active"] = active ? double(stats.memory_bytes) / double(active) : 0.0;
  state.counters["active_per_s"] = benchmark::Counter(double(active) * double(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_BakeTerrain(benchmark::State& state) {
  static const model::HeightMap map = bench_map();
  model::TerrainParams p;
  p.box = {{0, 0, 0}, {2560, 500, 2560}};
  p.amplitude = 4.0;
  p.water_level = 60.0;
  static const model::Terrain t(map, p);
  run(state, t, p.box, 2.0);
}
BENCHMARK(BM_BakeTerrain)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_BakeCloudLayer(benchmark::State& state) {
  model::CloudLayerParams p;
  p.box = {{0, 0, 0}, {2000, 400, 2000}};
  p.y0 = 0;
  p.y1 = 400;
  p.lower = 100;
  p.upper = 150;
  static const model::CloudLayer c(p);
  run(state, c, p.box, 5.0);
}
BENCHMARK(BM_BakeCloudLayer)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_BakeCumulus(benchmark::State& state) {
  model::CumulusParams p;
  p.box = {{-1000, 600, -1000}, {1000, 1800, 1000}};
  p.blob_count = 60;
  p.radius_min = 90;
  p.radius_max = 260;
  p.base_height = 700;
  p.noise_amplitude = 35;
  p.turbulence_amplitude = 25;
  p.noise_frequency = 0.01;
  static const model::Cumulus c(p);
  run(state, c, p.box, 8.0);
}
BENCHMARK(BM_BakeCumulus)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_BakeConstant(benchmark::State& state) {
  static const model::Constant c({.density = 0.5});
  run(state, c, {{0, 0, 0}, {512, 512, 512}}, 1.0);
}
BENCHMARK(BM_BakeConstant)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// kind = "vdb": a cumulus written to a .vdb, read back and resampled (fitted) onto a new lattice
void BM_BakeVdbImport(benchmark::State& state) {
  static const std::filesystem::path file = [] {
    model::CumulusParams p;
    p.box = {{-500, 0, -500}, {500, 800, 500}};
    p.blob_count = 40;
    p.radius_min = 60;
    p.radius_max = 160;
    const model::Cumulus c(p);
    const auto v = volume::bake(c, volume::Lattice::fit(p.box, 5.0), {}, {"src", {}});
    const auto f = std::filesystem::temp_directory_path() / "wg_bench_import.vdb";
    io::write_vdb(f, *v, {{"cloud"}, {}});
    return f;
  }();
  static const auto field = volume::load_vdb_field({.file = file, .fit = Box3d{{0, 0, 0}, {1000, 800, 1000}}});
  run(state, *field, {{0, 0, 0}, {1000, 800, 1000}}, 4.0);
}
BENCHMARK(BM_BakeVdbImport)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
