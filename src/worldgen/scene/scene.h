// The scene: what a scene file says, parsed and validated (SCENE-FORMAT.md is the contract;
// docs/scene-format.md lists every key). Loading runs in stages: TOML parse → this
// intermediate form with every key checked → instantiate (fields, bakes, files) in build.h.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include <worldgen/core/math.h>
#include <worldgen/model/cloud_layer.h>
#include <worldgen/model/constant.h>
#include <worldgen/model/cumulus.h>
#include <worldgen/model/terrain.h>
#include <worldgen/sim/thermo.h>
#include <worldgen/volume/vdb_field.h>

namespace wg::scene {

struct WorldDesc {
  uint64_t seed = 0;                  ///< `world.seed`
  uint64_t memory_budget_mib = 8192;  ///< `world.memory_budget_mib`
};

/// @brief `[export]`: how build writes files for other tools.
struct ExportDesc {
  std::string up_axis = "y";  ///< `export.up_axis`: "y" (ours and Houdini's) or "z" (Blender's): .vdb transforms, meshes
  bool nanovdb = false;       ///< `export.nanovdb`: also DIR/<name>.nvdb (NanoVDB) beside each .vdb
};

struct CameraDesc {
  Vec3d position{0.0, 120.0, -400.0};
  Vec3d look_at{0.0, 60.0, 0.0};
  Vec3d up{0.0, 1.0, 0.0};
  double fov = 45.0;  ///< vertical, degrees, (0, 180)
  int width = 640, height = 360;
  bool auto_exposure = false;  ///< `exposure = "auto"`: the PNG's EV from the image's log-average
  double exposure = 0.0;       ///< EV for the PNG (×2^EV), [−30, 30]; EXR holds the radiance itself
  std::string tone = "none";   ///< PNG tone curve: "none" (clip) | "aces" (filmic)
};

struct RenderDesc {
  std::string integrator = "raycast";  ///< "raycast" | "volpath"
  int spp = 4;
  double time = 0.0;                   ///< seconds of sampling (0 = no limit; spp is then the most)
  int max_depth = 8;                   ///< Mitsuba's counting; −1 unlimited
  std::string filter = "nearest";      ///< "nearest" | "trilinear": density between voxel centres
};

struct SkyDesc {
  std::string model = "gradient";  ///< "gradient" | "physical" (Hosek–Wilkie)
  Vec3d zenith{0.25, 0.45, 0.9};
  Vec3d horizon{0.7, 0.8, 0.95};
  // physical
  double turbidity = 3.0;          ///< [1, 10]
  Vec3d ground_albedo{0.3};        ///< [0, 1] per channel
  double sun_scale = 1.0, sky_scale = 1.0;  ///< × `scale`
  Vec3d sun_direction{0.0, 1.0, 0.0};       ///< toward the sun, resolved at load (any source)
  bool located = false;            ///< the sun from latitude / longitude / date / time
  double latitude = 0.0, longitude = 0.0, utc_offset = 0.0;
  int year = 2000, month = 6, day = 21;
  double hour = 12.0;              ///< local clock time, hours
  double sun_elevation = 90.0, sun_azimuth = 0.0;  ///< degrees, resolved at load
};

struct AtmosphereDesc {
  bool enabled = false;          ///< an [atmosphere] table is present
  double density = 1.0;          ///< Rayleigh multiplier, [0, 100]
  double haze = 1.0;             ///< Mie multiplier, [0, 100]
  double sea_level = 0.0;        ///< y of altitude 0, m
  std::optional<double> top;     ///< y of the air's ceiling (default: the scene's highest point)
};

struct LightDesc {
  std::string kind = "sun";  ///< "sun" | "point"
  Vec3d direction{0.3, 0.6, 0.2};
  Vec3d irradiance{3.0, 2.9, 2.7};
  Vec3d position{0.0};
  Vec3d intensity{0.0};
  bool from_sky = false;  ///< the physical sky's sun: its irradiance comes from the model
};

struct MaterialDesc {
  std::string name;
  Vec3d color{0.8};
  double kd = 1.0, ks = 0.0, shininess = 32.0, kr = 0.0, kt = 0.0, ior = 1.5;
  Vec3d sigma_s{0.0}, sigma_a{0.0};  ///< per unit density, 1/m, per RGB channel
  double phase_g = 0.0;
  Vec3d emission{0.0};
  bool builtin = false;  ///< added because a volume's default named it
};

struct ObjectDesc {
  std::string shape;  ///< sphere | plane | box | mesh | terrain_mesh
  Vec3d center{0.0};
  double radius = 1.0;
  Vec3d point{0.0}, normal{0.0, 1.0, 0.0};
  Box3d box;
  std::filesystem::path file;
  std::string terrain;
  int32_t material = 0;
};

struct TerrainDesc {
  std::filesystem::path heightmap;  ///< empty: a procedural terrain over a flat map
  bool fit_dem = false;
  double texel_size = 100.0;   ///< procedural only: `texel_size`, m, the detail's base wavelength
  double base_height = 0.0;    ///< procedural only: `base_height`, m above min.y
  model::TerrainParams params;
  std::vector<std::string> mesh_formats{"ply"};  ///< `output.mesh`
  std::vector<std::string> heightmap_formats;    ///< `output.heightmap`
  double mesh_spacing = 0.0;                     ///< `output.mesh_spacing`, m (0 = the voxel size)
};

/// @brief `kind = "air_mass"`: a box of air for `worldgen simulate` (SPEC.md §7a). Its
/// temperature is given at the box's floor (min.y) and falls with height at `lapse_rate`; its
/// humidity is relative (Kessler's q_vs at the base state's pressure), linear from the floor
/// to the top. Not baked and not rendered: the simulation's frames are.
struct AirMassDesc {
  std::optional<double> temperature;            ///< K at min.y
  std::optional<double> potential_temperature;  ///< K at min.y (instead of temperature)
  double lapse_rate = 6.5;                      ///< −dT/dy, K/km
  double relative_humidity = 0.5;               ///< [0, 1] at min.y
  double relative_humidity_top = 0.5;           ///< [0, 1] at max.y (default: relative_humidity)
  Vec3d wind{0.0};                              ///< m/s
};

struct VolumeDesc {
  std::string name, kind;
  std::string key;  ///< "volume[2]", for messages after parsing
  Box3d box;
  double voxel_size = 1.0;
  int64_t priority = 0;
  size_t order = 0;
  uint64_t seed = 0;
  std::variant<TerrainDesc, model::CloudLayerParams, model::CumulusParams, model::ConstantParams, volume::VdbFieldParams, AirMassDesc> params;
};

/// @brief The `[simulation]` table: the weather model's domain, grid, clock, boundaries,
/// background air and constants (SPEC.md §7a; docs/scene-format.md "Simulation").
struct SimulationDesc {
  bool present = false;
  Box3d domain;                    ///< `min`/`max` (default: the air masses' union)
  double cell_size = 250.0;        ///< m
  std::optional<double> time_step; ///< s; absent: per frame from `cfl`
  double cfl = 0.7;                ///< (0, 2): Δt = cfl · cell / max |u|, at most max_time_step
  double max_time_step = 10.0;     ///< s
  double physics_time_step = 2.5;  ///< s: longest sub-step of each cell's moist processes (0: one a step)
  double pressure_tolerance = 3e-5;  ///< m/s: root-mean-square divergence a pressure solve may leave (0: to round-off)
  double duration = 3600.0;        ///< s
  double output_interval = 60.0;   ///< s between frames
  double surface_pressure = 100000.0;  ///< Pa at the domain's floor
  std::string lateral = "open";    ///< "open" | "periodic"
  bool rain = true;                ///< false: cloud only (reversible)
  bool obstacles = true;           ///< the scene's solid voxels (terrain) block the flow
  uint64_t seed = 0;               ///< display rain (default: from world.seed)
  int64_t max_rain_drops = 100000; ///< display drops per frame, at most
  double drop_radius = 0.0;        ///< rendered drop radius, m (0: cell_size / 25)
  // the air outside every mass (and the base state)
  double temperature = 288.15;     ///< K at the domain's floor
  double lapse_rate = 6.5;         ///< K/km
  double relative_humidity = 0.0;  ///< [0, 1]
  Vec3d wind{0.0};                 ///< m/s
  sim::Constants constants;
};

struct Scene {
  std::filesystem::path file;
  WorldDesc world;
  ExportDesc exports;
  CameraDesc camera;
  RenderDesc render;
  SkyDesc sky;
  AtmosphereDesc atmosphere;
  std::vector<LightDesc> lights;
  std::vector<MaterialDesc> materials;
  std::vector<VolumeDesc> volumes;  ///< in file order
  std::vector<ObjectDesc> objects;
  SimulationDesc simulation;
  std::string text;  ///< the file's text (the simulation's state file keys on it)

  /// @brief Volumes in insertion order: descending `priority`, then file order.
  std::vector<const VolumeDesc*> insertion_order() const;
  std::vector<std::string> material_names() const;
};

/// @brief Parses and validates a scene file. Throws KeyError (file, key path, allowed range)
/// for any unknown key, wrong type or value out of range; never touches the output.
Scene load_scene(const std::filesystem::path& file);
/// @brief Same, from TOML text (`file` names it in messages and resolves relative paths).
Scene parse_scene(const std::string& text, const std::filesystem::path& file);

/// @brief The scene's clock as an EXR capture date ("YYYY:MM:DD HH:MM:SS"): the sky's date
/// and local time where the scene places the sun, else 2000-01-01 00:00, plus `seconds`
/// (a simulation's time). Files stamped with it, never with the wall clock, are the same
/// bytes on every run.
std::string scene_datetime(const Scene& scene, double seconds = 0.0);

}  // namespace wg::scene
