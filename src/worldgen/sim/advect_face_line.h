// The transport's inner loop (advect.cpp): the upwind fluxes of a line of faces, in a unit of
// its own, compiled with finite math and without signed zeros (the vectoriser then takes the
// limiters' minima and maxima as single min/max instructions, rather than compares and masks:
// the transport's loop a tenth faster). Neither option changes a value: the inputs are finite
// (solid cells read as 0), and where a slope's zero loses its sign (a min of −0 and +0), the
// slope is zero either way and so is what it adds to the face value.
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>

// The transport's loops compiled three times where the compiler can pick at run time (GCC's
// function multi-versioning): for AVX-512 (x86-64-v4, 8 doubles a vector), for AVX2 (4) and
// for the baseline x86-64 the rest is built for (2); their units are built without
// contraction, so that all round alike. Not under the sanitizers: the ifunc resolver runs while
// the program is relocated, before their runtimes are up (ThreadSanitizer's build crashed there).
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(__SANITIZE_THREAD__) && !defined(__SANITIZE_ADDRESS__)
#define WG_SIMD_CLONES __attribute__((target_clones("arch=x86-64-v4", "avx2", "default")))
#else
#define WG_SIMD_CLONES
#endif

namespace wg::sim::detail {

/// a where `mask` is all ones, b where it is zero: a select the loops vectorise (a ternary
/// of loaded values is control flow to the vectoriser), exact in every bit.
[[gnu::always_inline]] inline double pick(uint64_t mask, double a, double b) {
  return std::bit_cast<double>((std::bit_cast<uint64_t>(a) & mask) | (std::bit_cast<uint64_t>(b) & ~mask));
}

/// G[t] = F[t] · q_face of faces t = 0 … n − 1, each between cells L and R with neighbours LL
/// and RR along its normal (qLL … qRR the four cells' values, each a pointer to face 0's),
/// the upwind side's reconstruction limited by Koren's, the MC, van Leer's or the minmod
/// limiter; bit 0 of ok[t] says LL is there, bit 1 RR (a missing cell's slope is zero).
void face_line_koren(size_t n, const double* F, const uint8_t* ok, const double* qLL, const double* qL, const double* qR,
                     const double* qRR, double* G);
void face_line_mc(size_t n, const double* F, const uint8_t* ok, const double* qLL, const double* qL, const double* qR,
                  const double* qRR, double* G);
void face_line_van_leer(size_t n, const double* F, const uint8_t* ok, const double* qLL, const double* qL, const double* qR,
                        const double* qRR, double* G);
void face_line_minmod(size_t n, const double* F, const uint8_t* ok, const double* qLL, const double* qL, const double* qR,
                      const double* qRR, double* G);

}  // namespace wg::sim::detail
