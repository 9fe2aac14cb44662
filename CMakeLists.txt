cmake_minimum_required(VERSION 3.25)
project(worldgen VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Natural environments as sparse voxel volumes mixed with geometry")

option(WG_BUILD_TESTS "Build the unit test binary" ON)
option(WG_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(WG_BUILD_CLI "Build the worldgen command line" ON)
option(WG_BUILD_PYTHON "Build the Python module (pip install . sets it)" OFF)
if(SKBUILD)
  # `pip install .` (scikit-build-core) builds in build/ too: the module beside the rest, and
  # nothing already built is built again
  set(WG_BUILD_PYTHON ON)
endif()
option(WG_FUZZ "Build the libFuzzer targets in fuzz/ (clang; the libraries instrumented for coverage) and the unit tests, no CLI, benchmarks or Python" OFF)
set(WG_SANITIZE "" CACHE STRING "Sanitizers to build with, e.g. address;undefined")
# empty: the compiler's baseline x86-64, so that one binary runs on any x86-64 machine (the
# noise kernels choose SSE4, AVX2 or AVX-512 at run time); 'native' or 'x86-64-v3' for a
# machine-specific build
set(WG_ARCH "" CACHE STRING "Value of -march (empty: baseline x86-64, SIMD dispatched at run time; 'native' for this CPU)")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# every library position-independent: the same static libraries link into the command line
# and into the Python module (a shared object)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

find_program(WG_CCACHE ccache)
if(WG_CCACHE)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${WG_CCACHE})
  set(CMAKE_C_COMPILER_LAUNCHER ${WG_CCACHE})
endif()

include(cmake/WorldgenFlags.cmake)
include(cmake/WorldgenDeps.cmake)

enable_testing()
if(WG_FUZZ)
  # a fuzzing build is the libraries, the fuzz targets and (WG_BUILD_TESTS) the unit tests,
  # which scripts/sanitize.sh runs under the same ASan + UBSan
  set(WG_BUILD_CLI OFF)
  set(WG_BUILD_BENCH OFF)
  set(WG_BUILD_PYTHON OFF)
  target_compile_options(wg_optimize INTERFACE -fsanitize=fuzzer-no-link)
endif()
add_subdirectory(src/worldgen)
if(WG_FUZZ)
  add_subdirectory(fuzz)
endif()
if(WG_BUILD_CLI)
  add_subdirectory(apps/cli)
endif()
if(WG_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(WG_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(WG_BUILD_BENCH)
  add_subdirectory(bench)
endif()
