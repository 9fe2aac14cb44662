# One library per layer (DESIGN.md), dependencies pointing downward only. Each library sees
# only the headers of the layers it may use: its include root is a folder of the build,
# layers/<name>/worldgen/, holding links to just those layers' source folders, so that an
# include against the arrows does not compile (tests/check_layers.py says the same at test
# time, with the OpenVDB rule besides). Consumers get the union of what they link.
function(wg_library name)
  cmake_parse_arguments(A "" "" "SOURCES;LAYERS;PUBLIC;PRIVATE" ${ARGN})
  set(root ${CMAKE_BINARY_DIR}/layers/${name})
  file(MAKE_DIRECTORY ${root}/worldgen)
  foreach(layer IN LISTS A_LAYERS)
    if(NOT EXISTS ${root}/worldgen/${layer})
      file(CREATE_LINK ${PROJECT_SOURCE_DIR}/src/worldgen/${layer} ${root}/worldgen/${layer} SYMBOLIC)
    endif()
  endforeach()
  add_library(wg_${name} STATIC ${A_SOURCES})
  add_library(worldgen::${name} ALIAS wg_${name})
  target_include_directories(wg_${name} PUBLIC $<BUILD_INTERFACE:${root}>)
  target_link_libraries(wg_${name} PUBLIC ${A_PUBLIC} PRIVATE ${A_PRIVATE} wg_warnings wg_optimize)
  target_link_libraries(wg_${name} INTERFACE wg_optimize)
endfunction()

wg_library(core
  LAYERS core
  SOURCES core/error.cpp core/message.cpp core/atomic_file.cpp core/parallel.cpp
  PUBLIC fmt::fmt
  PRIVATE TBB::tbb)
wg_library(noise
  LAYERS core noise
  SOURCES noise/perlin.cpp noise/perlin_simd.cpp noise/fractal.cpp
  PUBLIC wg_core
  PRIVATE hwy::hwy)
wg_library(model
  LAYERS core noise model
  SOURCES model/field.cpp model/terrain.cpp model/cloud_layer.cpp model/cumulus.cpp model/constant.cpp
  PUBLIC wg_noise wg_core)
wg_library(volume
  LAYERS core noise model volume
  SOURCES volume/bake.cpp volume/vdb_field.cpp volume/vdb_isolated.cpp volume/render_volume.cpp
  PUBLIC wg_model wg_core
  PRIVATE OpenVDB::openvdb Imath::Imath TBB::tbb)
wg_library(io
  LAYERS core noise model volume io
  SOURCES io/heightmap_io.cpp io/mesh_io.cpp io/mesh_read.cpp io/vdb_io.cpp io/image_io.cpp
  PUBLIC wg_volume wg_model wg_core
  PRIVATE PkgConfig::OIIO GDAL::GDAL OpenVDB::openvdb TinyGLTF::TinyGLTF)
wg_library(geometry
  LAYERS core geometry
  SOURCES geometry/geometry.cpp
  PUBLIC wg_core
  PRIVATE embree)
wg_library(render
  LAYERS core noise model volume geometry render
  SOURCES render/camera.cpp render/sampling.cpp render/sky.cpp render/hosek_wilkie.cpp render/hosek_wilkie_data.cpp render/bsdf.cpp render/surfaces.cpp render/light_cache.cpp
          render/media.cpp render/integrator.cpp render/raycast.cpp render/volpath.cpp
          render/solar_position.cpp render/tonemap.cpp
  PUBLIC wg_geometry wg_volume wg_core
  PRIVATE TBB::tbb)
wg_library(sim
  LAYERS core noise model volume sim
  SOURCES sim/thermo.cpp sim/projection.cpp sim/microphysics.cpp sim/dynamics.cpp sim/advect_velocity_simd.cpp sim/advect.cpp sim/advect_face_line.cpp sim/model.cpp
          sim/rain_particles.cpp
  PUBLIC wg_core
  PRIVATE TBB::tbb hypre::hypre hwy::hwy)
wg_library(scene
  LAYERS core noise model volume geometry io render sim scene
  SOURCES scene/toml_reader.cpp scene/scene.cpp scene/scene_volumes.cpp scene/build.cpp scene/bricks.cpp scene/render_job.cpp scene/simulate.cpp
  PUBLIC wg_render wg_sim wg_volume wg_model wg_core tomlplusplus::tomlplusplus
  PRIVATE wg_io TBB::tbb)
# NanoVDB's HDDA calls fminf per step; without finite-math gcc emits a libm call (a third of
# the render time). The march code never relies on NaN or infinity.
set_source_files_properties(volume/render_volume.cpp PROPERTIES COMPILE_OPTIONS "-ffinite-math-only")
# the wind's SIMD rows must round as the scalar path does: no fused multiply–adds
set_source_files_properties(sim/advect_velocity_simd.cpp sim/advect.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
# the transport's face loop: min and max as single instructions (advect_face_line.h: no value changes)
set_source_files_properties(sim/advect_face_line.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;-ffinite-math-only;-fno-signed-zeros")
