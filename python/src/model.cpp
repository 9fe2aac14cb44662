// worldgen.model: every model's parameters as a class with the C++ names and defaults, and
// the models' fields evaluated over numpy arrays (SPEC §3–§5).
#include "common.h"

#include <fmt/format.h>

#include <worldgen/core/param_error.h>
#include <worldgen/core/parallel.h>
#include <worldgen/model/cloud_layer.h>
#include <worldgen/model/constant.h>
#include <worldgen/model/cumulus.h>
#include <worldgen/model/terrain.h>

namespace wgpy {

namespace {

// f(i) → value for every point
template <typename R, typename F>
nb::ndarray<nb::numpy, R> over_points(const char* what, std::initializer_list<const In<double>*> coords, F&& f) {
  return map_points<R, double>(
      what, coords, [&](const auto&, R* out, size_t a, size_t b) {
        for (size_t i = a; i < b; ++i) out[i] = R(f(i));
      },
      1024);
}

}  // namespace

void bind_model(nb::module_& m) {
  using namespace wg::model;
  using wg::noise::FractalParams;

  nb::class_<CloudLayerParams>(m, "CloudLayerParams", "A cloud deck (SPEC §4): fBm between y0 and y1 with fuzzy zones.")
      .def(nb::init<>())
      .def_rw("box", &CloudLayerParams::box, "((min x, y, z), (max x, y, z)), m")
      .def_rw("y0", &CloudLayerParams::y0)
      .def_rw("y1", &CloudLayerParams::y1)
      .def_rw("lower", &CloudLayerParams::lower)
      .def_rw("upper", &CloudLayerParams::upper)
      .def_rw("n_lower", &CloudLayerParams::n_lower)
      .def_rw("n_upper", &CloudLayerParams::n_upper)
      .def_rw("coverage", &CloudLayerParams::coverage)
      .def_rw("density", &CloudLayerParams::density)
      .def_rw("edge_falloff", &CloudLayerParams::edge_falloff)
      .def_rw("fbm", &CloudLayerParams::fbm)
      .def_rw("material", &CloudLayerParams::material)
      .def_rw("seed", &CloudLayerParams::seed)
      .def("validate", &CloudLayerParams::validate);
  nb::class_<CloudLayer>(m, "CloudLayer", "The cloud-deck field.")
      .def(nb::init<const CloudLayerParams&>(), nb::arg("params"))
      .def_prop_ro("params", &CloudLayer::params)
      .def(
          "density",
          [](const CloudLayer& c, const In<double>& x, const In<double>& y, const In<double>& z) {
            const double *px = x.data(), *py = y.data(), *pz = z.data();
            return over_points<float>("CloudLayer.density", {&x, &y, &z}, [&](size_t i) { return c.density(wg::Vec3d(px[i], py[i], pz[i])); });
          },
          nb::arg("x"), nb::arg("y"), nb::arg("z"), "Density at world points (float64 arrays of one shape) → float32.")
      .def("zone_factor", &CloudLayer::zone_factor, nb::arg("y"));

  nb::class_<Blob>(m, "Blob", "A metaball of a cumulus: centre (m) and radius of influence b (m).")
      .def(nb::init<>())
      .def("__init__", [](Blob* b, const wg::Vec3d& c, double r) { new (b) Blob{c, r}; }, nb::arg("center"), nb::arg("radius"))
      .def_rw("center", &Blob::center)
      .def_rw("radius", &Blob::radius);
  m.def("blob_field", &blob_field, nb::arg("r"), nb::arg("b"), "Ebert's field function F(r) for radius of influence b.");
  nb::class_<CumulusParams>(m, "CumulusParams", "Cumulus clouds (SPEC §5): metaballs, noise and turbulence.")
      .def(nb::init<>())
      .def_rw("box", &CumulusParams::box)
      .def_rw("blobs", &CumulusParams::blobs)
      .def_rw("clouds", &CumulusParams::clouds)
      .def_rw("blob_count", &CumulusParams::blob_count)
      .def_rw("radius_min", &CumulusParams::radius_min)
      .def_rw("radius_max", &CumulusParams::radius_max)
      .def_rw("flat_base", &CumulusParams::flat_base)
      .def_rw("base_height", &CumulusParams::base_height)
      .def_rw("noise_amplitude", &CumulusParams::noise_amplitude)
      .def_rw("turbulence_amplitude", &CumulusParams::turbulence_amplitude)
      .def_rw("noise_frequency", &CumulusParams::noise_frequency)
      .def_rw("turbulence_octaves", &CumulusParams::turbulence_octaves)
      .def_rw("B", &CumulusParams::B)
      .def_rw("max_density", &CumulusParams::max_density)
      .def_rw("k", &CumulusParams::k)
      .def_rw("seed", &CumulusParams::seed)
      .def("validate", &CumulusParams::validate);
  nb::class_<Cumulus>(m, "Cumulus", "The cumulus field.")
      .def(nb::init<const CumulusParams&>(), nb::arg("params"))
      .def_prop_ro("params", &Cumulus::params)
      .def_prop_ro("blobs", &Cumulus::blobs, "The placed blobs.")
      .def_prop_ro("base_height", &Cumulus::base_height)
      .def(
          "density",
          [](const Cumulus& c, const In<double>& x, const In<double>& y, const In<double>& z) {
            const double *px = x.data(), *py = y.data(), *pz = z.data();
            return over_points<float>("Cumulus.density", {&x, &y, &z}, [&](size_t i) { return c.density(wg::Vec3d(px[i], py[i], pz[i])); });
          },
          nb::arg("x"), nb::arg("y"), nb::arg("z"), "Density at world points → float32.");

  nb::class_<ConstantParams>(m, "ConstantParams", "A box of one element at one density.")
      .def(nb::init<>())
      .def_rw("density", &ConstantParams::density)
      .def("validate", &ConstantParams::validate);

  nb::class_<TerrainParams>(m, "TerrainParams", "Terrain from a height map (SPEC §3): scale, datum, detail fractal, water.")
      .def(nb::init<>())
      .def_rw("box", &TerrainParams::box, "the map spans its x–z rectangle")
      .def_rw("height_scale", &TerrainParams::height_scale)
      .def_rw("datum", &TerrainParams::datum)
      .def_rw("water_level", &TerrainParams::water_level)
      .def_rw("detail", &TerrainParams::detail)
      .def_rw("gradient_weight", &TerrainParams::gradient_weight)
      .def_rw("amplitude", &TerrainParams::amplitude)
      .def_rw("surface_depth", &TerrainParams::surface_depth)
      .def_rw("seed", &TerrainParams::seed)
      .def("validate", &TerrainParams::validate);
  nb::class_<Terrain>(m, "Terrain", "A terrain field over a height map.")
      .def(
          "__init__",
          [](Terrain* t, const nb::ndarray<const float, nb::ndim<2>, nb::c_contig, nb::device::cpu>& heights, const TerrainParams& params,
             bool metres) {
            HeightMap map;
            map.height = int(heights.shape(0));
            map.width = int(heights.shape(1));
            map.texels.assign(heights.data(), heights.data() + heights.size());
            map.metres = metres;
            map.source = "<numpy>";
            params.validate();
            new (t) Terrain(map, params);
          },
          nb::arg("heights"), nb::arg("params"), nb::arg("metres") = true,
          "heights: float32 [rows along +z, columns along +x]; metres: values in metres (else normalised [0, 1] samples).")
      .def_prop_ro("params", &Terrain::params)
      .def_prop_ro("min_height", &Terrain::min_height)
      .def_prop_ro("max_height", &Terrain::max_height)
      .def(
          "height",
          [](const Terrain& t, const In<double>& x, const In<double>& z) {
            const double *px = x.data(), *pz = z.data();
            return over_points<double>("Terrain.height", {&x, &z}, [&](size_t i) { return t.height(px[i], pz[i]); });
          },
          nb::arg("x"), nb::arg("z"), "Surface height (world y, m) with detail, at (x, z) arrays → float64.")
      .def(
          "slope_degrees",
          [](const Terrain& t, const In<double>& x, const In<double>& z) {
            const double *px = x.data(), *pz = z.data();
            return over_points<double>("Terrain.slope_degrees", {&x, &z}, [&](size_t i) { return t.slope_degrees(px[i], pz[i]); });
          },
          nb::arg("x"), nb::arg("z"));
}

}  // namespace wgpy
