# One test binary from every *_test.cpp beside the code (pbrt), registered with CTest.
file(GLOB_RECURSE WG_TEST_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/worldgen/*_test.cpp)
add_executable(worldgen_tests ${WG_TEST_SOURCES})
target_link_libraries(worldgen_tests PRIVATE wg_scene wg_sim wg_render wg_geometry wg_io wg_volume wg_model wg_noise wg_core
                      OpenVDB::openvdb Imath::Imath TBB::tbb GTest::gtest_main wg_warnings wg_optimize)
target_compile_definitions(worldgen_tests PRIVATE WG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
include(GoogleTest)
gtest_discover_tests(worldgen_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)

# End-to-end tests of the command line (pytest), run by scripts/test.sh after ctest.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME layering COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_layers.py)
set_tests_properties(layering PROPERTIES LABELS unit)

# The library's noise at given points, for the Python module's bit-for-bit test
add_executable(wg_noise_values tools/noise_values.cpp)
target_link_libraries(wg_noise_values PRIVATE wg_noise wg_core wg_warnings wg_optimize)

# The whole unit suite again on each SIMD path the run-time dispatch can take (WG_SIMD limits
# it; on a CPU without AVX-512 the avx512 run takes the best it has)
foreach(simd avx2 avx512)
  add_test(NAME unit_simd_${simd} COMMAND worldgen_tests --gtest_brief=1)
  set_tests_properties(unit_simd_${simd} PROPERTIES ENVIRONMENT WG_SIMD=${simd} LABELS unit)
endforeach()

# OpenVDB's own reader in-process, for the regression inputs of the isolated .vdb reader
add_executable(wg_vdb_inprocess tools/vdb_inprocess.cpp)
target_link_libraries(wg_vdb_inprocess PRIVATE OpenVDB::openvdb Imath::Imath TBB::tbb wg_warnings)
