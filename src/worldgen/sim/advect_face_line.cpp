#include <worldgen/sim/advect_face_line.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include <worldgen/sim/advect.h>

namespace wg::sim::detail {

namespace {

// ---- limiters: the limited slope σ of the upwind cell, whose face value is q + σ/2 ----------
// a = q − q_behind, b = q_ahead − q along the flow. Written without comparisons of a and b
// (which would keep the loops from vectorising): with s the sign of a, s·b < 0 (an extremum)
// makes the minimum negative and the slope zero, as does a = 0 (a flat or missing side).

template <Limiter L>
[[gnu::always_inline]] inline double limited_slope(double a, double b) {
  const double s = std::copysign(1.0, a), sa = std::abs(a), sb = s * b;
  double m;
  if constexpr (L == Limiter::Koren) {
    m = std::min(std::min(2.0 * sa, 2.0 * sb), (sa + 2.0 * sb) * (1.0 / 3.0));
  } else if constexpr (L == Limiter::MonotonizedCentral) {
    m = std::min(std::min(2.0 * sa, 2.0 * sb), 0.5 * (sa + sb));
  } else if constexpr (L == Limiter::VanLeer) {
    return (a * std::abs(b) + sa * b) / std::max(sa + std::abs(b), std::numeric_limits<double>::min());
  } else {
    m = std::min(sa, sb);
  }
  return s * std::max(m, 0.0);
}

/// The flux F · q_face through a face between cells L (below along the axis) and R, from the
/// four cells LL, L, R, RR along its normal: the upwind cell's reconstruction, its cells
/// chosen by the sign of F without branches (so the loops vectorise) and limited once. Bit 0
/// of `ok` says LL is there (not a wall, an open side's outside or a solid), bit 1 the same of
/// RR; a missing cell makes its slope zero. All four values must be finite (solid cells read
/// as 0, see below).
template <Limiter L>
[[gnu::always_inline]] inline double upwind_flux(double F, double qLL, double qL, double qR, double qRR, double there_L,
                                                 double there_R) {
  const uint64_t pos = uint64_t(0) - uint64_t(F > 0.0);
  const double up = pick(pos, qL, qR), down = pick(pos, qR, qL), behind = pick(pos, qLL, qRR), there = pick(pos, there_L, there_R);
  return F * (up + 0.5 * limited_slope<L>(there * (up - behind), down - up));
}

/// The flags of `ok` become 0/1 doubles first, in a loop of their own: in one loop with the
/// doubles, their single bytes would make the vectoriser take 64 faces a vector iteration (a
/// register of bytes), leaving up to 63 of a row of 120 to its scalar remainder — most of the
/// loop's time. Alone, the fluxes' loop takes 8 a vector (AVX-512) and leaves at most 7.
template <Limiter L>
[[gnu::always_inline]] inline void face_line_body(size_t n, const double* F, const uint8_t* ok, const double* qLL, const double* qL,
                                                  const double* qR, const double* qRR, double* G) {
  constexpr size_t kChunk = 256;
  alignas(64) double there_L[kChunk], there_R[kChunk];
  for (size_t t0 = 0; t0 < n; t0 += kChunk) {
    const size_t m = std::min(kChunk, n - t0);
    const uint8_t* okc = ok + t0;
    for (size_t t = 0; t < m; ++t) {
      there_L[t] = double(okc[t] & 1u);
      there_R[t] = double((okc[t] >> 1) & 1u);
    }
    const double *Fc = F + t0, *a = qLL + t0, *b = qL + t0, *c = qR + t0, *d = qRR + t0;
    double* Gc = G + t0;
    for (size_t t = 0; t < m; ++t) Gc[t] = upwind_flux<L>(Fc[t], a[t], b[t], c[t], d[t], there_L[t], there_R[t]);
  }
}

}  // namespace

// The transport's inner loop, most of its time, compiled three times (WG_SIMD_CLONES): this
// file is compiled without contraction (-ffp-contract=off), so no version fuses a
// multiply–add and all round alike, and with finite math and no signed zeros (the header
// says why that changes no value); the AVX-512 one saves a fifth to a third of AVX2's time.
#define WG_FACE_LINE(NAME, LIMITER)                                                                                      \
  WG_SIMD_CLONES void NAME(size_t n, const double* F, const uint8_t* ok, const double* qLL, const double* qL,           \
                           const double* qR, const double* qRR, double* G) {                                            \
    face_line_body<LIMITER>(n, F, ok, qLL, qL, qR, qRR, G);                                                             \
  }
WG_FACE_LINE(face_line_koren, Limiter::Koren)
WG_FACE_LINE(face_line_mc, Limiter::MonotonizedCentral)
WG_FACE_LINE(face_line_van_leer, Limiter::VanLeer)
WG_FACE_LINE(face_line_minmod, Limiter::Minmod)
#undef WG_FACE_LINE

}  // namespace wg::sim::detail
