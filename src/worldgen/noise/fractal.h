// Fractal sums over improved Perlin noise: turbulence, vector noise, fBm with the
// limiting-factor table, and Musgrave's multifractal family. SPEC.md §2 and §3.
//
//   turbulence(p) = Σ_{i<octaves} |noise(p·2^i)| / 2^i                      (Perlin 1985)
//   fBm(p)        = Σ_{i<octaves} w_i · noise(p·λ^i),  w default λ^(−H·i)    (Musgrave)
//   hybrid(p, g)  : signal = (noise(p) + offset + g)·w_0, result = weight = signal; then per
//                   octave p ← p·λ, weight ← min(weight, 1), signal = (noise(p)+offset+g)·w_i,
//                   result += weight·signal, weight ← weight·signal          (SPEC §3 reading)
//   multifractal, heterogeneous terrain, ridged multifractal: Musgrave, "Texturing & Modeling".
#pragma once

#include <cstdint>
#include <string_view>
#include <vector>

#include <worldgen/core/math.h>
#include <worldgen/noise/perlin.h>

namespace wg::noise {

enum class FractalKind {
  Fbm,                 ///< Σ w_i noise(p λ^i)
  Multifractal,        ///< Π (noise + offset)·w_i
  HybridMultifractal,  ///< SPEC §3, the paper's terrain function
  RidgedMultifractal,  ///< (offset − |noise|)² cascaded with gain
  HeteroTerrain,       ///< heterogeneous terrain: increments scaled by the running value
};

/// @brief Parses "fbm", "multifractal", "hybrid_multifractal", "ridged", "hetero".
bool parse_fractal_kind(std::string_view name, FractalKind& out);
std::string_view fractal_kind_name(FractalKind kind);

/// @brief Parameters of every fractal function (scene key names in comments).
struct FractalParams {
  FractalKind kind = FractalKind::Fbm;  ///< `function`
  int octaves = 6;                      ///< `octaves`, count, [1, 16]
  double lacunarity = 2.0;              ///< `lacunarity` λ (the paper's "espaçamento"), [1.01, 8]
  double H = 1.0;                       ///< `H`, spectral exponent of the default weights, [0, 2]
  double offset = 0.7;                  ///< `offset`, multifractal offset, [0, 4]
  double gain = 2.0;                    ///< `gain`, ridged multifractal feedback, [0, 8]
  double frequency = 1.0;               ///< `frequency`, base frequency in 1/m (p is scaled by it), (0, 1e3]
  std::vector<double> weights;          ///< `weights`, the limiting-factor table w_i in [0, 1]; empty = λ^(−H·i)

  /// @brief Throws ParamError naming the key on any value out of range.
  void validate() const;
};

/// @brief A fractal function with its weights precomputed. Immutable and thread-safe.
class Fractal {
 public:
  Fractal(const FractalParams& params, uint64_t seed);

  const FractalParams& params() const { return m_params; }
  const std::vector<float>& weights() const { return m_weights; }
  const Perlin& perlin() const { return m_perlin; }

  /// @brief The fractal at p (p is multiplied by `frequency` first). `g` is the paper's
  /// steepness term, added to the noise inside the multifractal functions (0 elsewhere).
  float eval3(const Vec3f& p, float g = 0.0f) const;
  float eval2(float x, float y, float g = 0.0f) const;
  /// @brief Batched: out[i] = eval3((x[i], y[i], z[i]), g ? g[i] : 0).
  void eval3(const float* x, const float* y, const float* z, const float* g, float* out, size_t n) const;
  void eval2(const float* x, const float* y, const float* g, float* out, size_t n) const;
  /// @brief A uniform grid (world coordinates, before `frequency`): out[(k·ny + j)·nx + i] =
  /// eval3(p0 + (i, j, k)·step), every octave's noise by rows (Perlin::noise3_row).
  void grid3(const Vec3f& p0, const Vec3f& step, int nx, int ny, int nz, float* out) const;

 private:
  template <typename NoiseFn> float evaluate(NoiseFn&& noise, float g) const;
  template <typename NoiseBatch> void evaluate_batch(NoiseBatch&& noise, const float* g, float* out, size_t n) const;
  static constexpr size_t kChunk = 256;

  FractalParams m_params;
  Perlin m_perlin;
  std::vector<float> m_weights;
  float m_lacunarity, m_frequency, m_offset, m_gain;
};

/// @brief Perlin 1985 turbulence with `octaves` octaves. Pure; ~octaves × noise cost.
float turbulence(const Perlin& perlin, const Vec3f& p, int octaves);

/// @brief Three decorrelated noises (domains offset by large non-lattice vectors).
Vec3f vector_noise(const Perlin& perlin, const Vec3f& p);
/// @brief Three decorrelated turbulences, same offsets as vector_noise.
Vec3f vector_turbulence(const Perlin& perlin, const Vec3f& p, int octaves);

/// @brief The domain offsets used to decorrelate components (public for tests).
inline constexpr Vec3f kDecorrelate[3] = {{0.0f, 0.0f, 0.0f}, {31.416f, -47.853f, 12.793f}, {-71.337f, 23.127f, 89.541f}};

}  // namespace wg::noise

namespace wg::noise {

/// @brief Closed interval, for conservative bounds of fractal sums.
struct Interval {
  double lo = 0, hi = 0;
};

/// @brief A guaranteed range of Fractal::eval for |noise| ≤ noise_bound and g in `g`, by
/// interval arithmetic over the octave loop. Loose but certain: used to skip empty space.
Interval fractal_bound(const FractalParams& params, const std::vector<float>& weights, Interval g, double noise_bound);

/// @brief A bound on |noise| for improved Perlin (3D and 2D with our gradient sets), with margin.
inline constexpr double kNoiseBound = 1.5;

}  // namespace wg::noise
