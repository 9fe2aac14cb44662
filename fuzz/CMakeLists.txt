# Fuzz targets (libFuzzer, clang only) for every reader of outside bytes: `WG_FUZZ=ON` with
# clang builds them beside the libraries, the libraries instrumented for coverage
# (-fsanitize=fuzzer-no-link, added in the top-level CMakeLists) and, with
# WG_SANITIZE="address;undefined", checked by ASan and UBSan. scripts/fuzz.sh builds and
# runs them; fuzz/README.md says how to run a long campaign.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "WG_FUZZ=ON needs clang (libFuzzer): configure with CC=clang-14 CXX=clang++-14")
endif()

function(wg_fuzz_target name)
  add_executable(${name} targets/${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN} wg_warnings wg_optimize)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

wg_fuzz_target(fuzz_scene wg_scene wg_core)
wg_fuzz_target(fuzz_ply wg_io wg_core)
wg_fuzz_target(fuzz_obj wg_io wg_core)
wg_fuzz_target(fuzz_heightmap wg_io wg_core)
wg_fuzz_target(fuzz_vdb_header wg_volume wg_core OpenVDB::openvdb Imath::Imath TBB::tbb)
wg_fuzz_target(fuzz_vdb wg_volume wg_core OpenVDB::openvdb Imath::Imath TBB::tbb)
wg_fuzz_target(fuzz_state wg_sim wg_core)
