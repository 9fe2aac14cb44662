# Warning, optimisation and sanitizer flags as INTERFACE targets (linked by every target).
add_library(wg_warnings INTERFACE)
add_library(worldgen::warnings ALIAS wg_warnings)
target_compile_options(wg_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wdouble-promotion
  -Wno-missing-field-initializers)

add_library(wg_optimize INTERFACE)
add_library(worldgen::optimize ALIAS wg_optimize)
if(WG_ARCH)
  target_compile_options(wg_optimize INTERFACE -march=${WG_ARCH})
  # Highway's AVX2/AVX-512 targets also require AES and CLMUL (every AVX2 CPU has them);
  # without these flags its static dispatch falls back to SSSE3 (4 lanes).
  if(WG_ARCH MATCHES "^x86-64-v[34]$")
    target_compile_options(wg_optimize INTERFACE -maes -mpclmul)
  endif()
endif()
# Same results whatever the optimiser does with contraction: keep FMA contraction on (it is
# deterministic for one build), never fast-math (it breaks NaN checks and reproducibility).
target_compile_options(wg_optimize INTERFACE -fno-math-errno)

if(WG_SANITIZE)
  string(REPLACE ";" "," _wg_san "${WG_SANITIZE}")
  target_compile_options(wg_optimize INTERFACE -fsanitize=${_wg_san} -fno-omit-frame-pointer)
  target_link_options(wg_optimize INTERFACE -fsanitize=${_wg_san})
  if("thread" IN_LIST WG_SANITIZE)
    # TSan cannot see oneTBB's task hand-offs inside libtbb: the loops run on std::threads
    # (core/parallel.cpp, docs/decisions.md 58)
    target_compile_definitions(wg_optimize INTERFACE WG_PARALLEL_STD_THREADS=1)
  endif()
endif()
