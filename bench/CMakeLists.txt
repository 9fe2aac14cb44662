# Benchmarks (not tests): figures for the issue notes. bench/run_all.sh runs them all.
find_library(WG_LIBNOISE noise)
find_path(WG_LIBNOISE_INCLUDE noise.h PATH_SUFFIXES libnoise)
add_executable(wg_bench_noise noise_bench.cpp)
target_link_libraries(wg_bench_noise PRIVATE wg_noise benchmark::benchmark wg_optimize)
if(WG_LIBNOISE AND WG_LIBNOISE_INCLUDE)
  target_include_directories(wg_bench_noise SYSTEM PRIVATE ${WG_LIBNOISE_INCLUDE})
  target_link_libraries(wg_bench_noise PRIVATE ${WG_LIBNOISE})
else()
  message(FATAL_ERROR "libnoise (Debian libnoise-dev) is needed by bench/noise_bench.cpp; or configure with -DWG_BUILD_BENCH=OFF")
endif()

add_executable(wg_bench_bake bake_bench.cpp)
target_link_libraries(wg_bench_bake PRIVATE wg_io wg_volume wg_model wg_core benchmark::benchmark wg_optimize)

add_executable(wg_bench_sim sim_bench.cpp)
target_link_libraries(wg_bench_sim PRIVATE wg_sim wg_core benchmark::benchmark wg_optimize)
