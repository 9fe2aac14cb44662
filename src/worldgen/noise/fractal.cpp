// SPEC.md §2 (turbulence, vector noise, fBm with the limiting-factor table) and §3 (the
// paper's hybrid multifractal reading, Musgrave's terrain functions).
#include <worldgen/noise/fractal.h>

#include <algorithm>
#include <cmath>

#include <worldgen/core/param_error.h>

namespace wg::noise {

bool parse_fractal_kind(std::string_view name, FractalKind& out) {
  if (name == "fbm") out = FractalKind::Fbm;
  else if (name == "multifractal") out = FractalKind::Multifractal;
  else if (name == "hybrid_multifractal") out = FractalKind::HybridMultifractal;
  else if (name == "ridged") out = FractalKind::RidgedMultifractal;
  else if (name == "hetero") out = FractalKind::HeteroTerrain;
  else return false;
  return true;
}

std::string_view fractal_kind_name(FractalKind kind) {
  switch (kind) {
    case FractalKind::Fbm: return "fbm";
    case FractalKind::Multifractal: return "multifractal";
    case FractalKind::HybridMultifractal: return "hybrid_multifractal";
    case FractalKind::RidgedMultifractal: return "ridged";
    case FractalKind::HeteroTerrain: return "hetero";
  }
  return "?";
}

void FractalParams::validate() const {
  require_range("octaves", octaves, 1, 16);
  require_range("lacunarity", lacunarity, 1.01, 8.0);
  require_range("H", H, 0.0, 2.0);
  require_range("offset", offset, 0.0, 4.0);
  require_range("gain", gain, 0.0, 8.0);
  if (!(frequency > 0.0 && frequency <= 1e3))
    throw ParamError("frequency", fmt::format("must be in (0, 1000] 1/m, got {}", frequency));
  if (!weights.empty() && int(weights.size()) != octaves)
    throw ParamError("weights", fmt::format("must have one entry per octave ({}), got {}", octaves, weights.size()));
  for (size_t i = 0; i < weights.size(); ++i)
    if (!(weights[i] >= 0.0 && weights[i] <= 1.0))
      throw ParamError(fmt::format("weights[{}]", i), fmt::format("must be in [0, 1], got {}", weights[i]));
}

Fractal::Fractal(const FractalParams& params, uint64_t seed)
    : m_params(params), m_perlin(seed),
      m_lacunarity(float(params.lacunarity)), m_frequency(float(params.frequency)),
      m_offset(float(params.offset)), m_gain(float(params.gain)) {
  params.validate();
  m_weights.resize(size_t(params.octaves));
  for (int i = 0; i < params.octaves; ++i)
    m_weights[size_t(i)] = params.weights.empty() ? float(std::pow(params.lacunarity, -params.H * i))
                                                  : float(params.weights[size_t(i)]);
}

// One loop body for 2D and 3D: `noise(scale)` returns the noise at p·frequency·scale.
template <typename NoiseFn>
inline float Fractal::evaluate(NoiseFn&& noise, float g) const {
  const int n = m_params.octaves;
  const float* w = m_weights.data();
  float scale = 1.0f;
  switch (m_params.kind) {
    case FractalKind::Fbm: {
      float sum = 0.0f;
      for (int i = 0; i < n; ++i, scale *= m_lacunarity) sum += w[i] * noise(scale);
      return sum;
    }
    case FractalKind::Multifractal: {
      float value = 1.0f;
      for (int i = 0; i < n; ++i, scale *= m_lacunarity) value *= (noise(scale) + m_offset + g) * w[i];
      return value;
    }
    case FractalKind::HybridMultifractal: {
      float signal = (noise(scale) + m_offset + g) * w[0];
      float result = signal, weight = signal;
      for (int i = 1; i < n; ++i) {
        scale *= m_lacunarity;
        weight = std::min(weight, 1.0f);
        signal = (noise(scale) + m_offset + g) * w[i];
        result += weight * signal;
        weight *= signal;
      }
      return result;
    }
    case FractalKind::RidgedMultifractal: {
      float signal = m_offset + g - std::fabs(noise(scale));
      signal *= signal;
      float result = signal;
      for (int i = 1; i < n; ++i) {
        scale *= m_lacunarity;
        const float weight = std::clamp(signal * m_gain, 0.0f, 1.0f);
        signal = m_offset + g - std::fabs(noise(scale));
        signal *= signal;
        signal *= weight;
        result += signal * w[i];
      }
      return result;
    }
    case FractalKind::HeteroTerrain: {
      float value = m_offset + g + noise(scale);
      for (int i = 1; i < n; ++i) {
        scale *= m_lacunarity;
        value += (noise(scale) + m_offset + g) * w[i] * value;
      }
      return value;
    }
  }
  return 0.0f;
}

float Fractal::eval3(const Vec3f& p, float g) const {
  const Vec3f q = p * m_frequency;
  return evaluate([&](float s) { return m_perlin.noise3(q.x * s, q.y * s, q.z * s); }, g);
}

float Fractal::eval2(float x, float y, float g) const {
  const float qx = x * m_frequency, qy = y * m_frequency;
  return evaluate([&](float s) { return m_perlin.noise2(qx * s, qy * s); }, g);
}

// Batched evaluation, octave-major over chunks: each octave is one batched (SIMD) noise call
// over the chunk, the per-kind recurrences run on arrays.
template <typename NoiseBatch>
void Fractal::evaluate_batch(NoiseBatch&& noise, const float* g, float* out, size_t n) const {
  const int oct = m_params.octaves;
  const float* w = m_weights.data();
  float nv[kChunk], weight[kChunk], gv[kChunk];
  for (size_t c0 = 0; c0 < n; c0 += kChunk) {
    const size_t m = std::min(kChunk, n - c0);
    for (size_t i = 0; i < m; ++i) gv[i] = g ? g[c0 + i] : 0.0f;
    float* res = out + c0;
    float scale = 1.0f;
    for (int o = 0; o < oct; ++o, scale *= m_lacunarity) {
      noise(c0, m, scale, nv);
      const float wo = w[o];
      switch (m_params.kind) {
        case FractalKind::Fbm:
          for (size_t i = 0; i < m; ++i) res[i] = (o == 0 ? 0.0f : res[i]) + wo * nv[i];
          break;
        case FractalKind::Multifractal:
          for (size_t i = 0; i < m; ++i) res[i] = (o == 0 ? 1.0f : res[i]) * ((nv[i] + m_offset + gv[i]) * wo);
          break;
        case FractalKind::HybridMultifractal:
          for (size_t i = 0; i < m; ++i) {
            const float signal = (nv[i] + m_offset + gv[i]) * wo;
            if (o == 0) {
              res[i] = weight[i] = signal;
            } else {
              const float wt = std::min(weight[i], 1.0f);
              res[i] += wt * signal;
              weight[i] = wt * signal;
            }
          }
          break;
        case FractalKind::RidgedMultifractal:
          for (size_t i = 0; i < m; ++i) {
            float signal = m_offset + gv[i] - std::fabs(nv[i]);
            signal *= signal;
            if (o == 0) {
              res[i] = signal;
            } else {
              signal *= std::clamp(weight[i] * m_gain, 0.0f, 1.0f);
              res[i] += signal * wo;
            }
            weight[i] = signal;  // the previous octave's signal feeds the next weight
          }
          break;
        case FractalKind::HeteroTerrain:
          for (size_t i = 0; i < m; ++i)
            res[i] = o == 0 ? m_offset + gv[i] + nv[i] : res[i] + (nv[i] + m_offset + gv[i]) * wo * res[i];
          break;
      }
    }
  }
}

void Fractal::eval3(const float* x, const float* y, const float* z, const float* g, float* out, size_t n) const {
  float qx[kChunk], qy[kChunk], qz[kChunk];
  evaluate_batch(
      [&](size_t c0, size_t m, float s, float* nv) {
        for (size_t i = 0; i < m; ++i) {
          qx[i] = x[c0 + i] * m_frequency * s;
          qy[i] = y[c0 + i] * m_frequency * s;
          qz[i] = z[c0 + i] * m_frequency * s;
        }
        m_perlin.noise3(qx, qy, qz, nv, m);
      },
      g, out, n);
}

void Fractal::grid3(const Vec3f& p0, const Vec3f& step, int nx, int ny, int nz, float* out) const {
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j) {
      const float y = std::fma(float(j), step.y, p0.y), z = std::fma(float(k), step.z, p0.z);
      evaluate_batch(
          [&](size_t c0, size_t m, float s, float* nv) {
            const float f = m_frequency * s;
            m_perlin.noise3_row(std::fma(float(c0), step.x, p0.x) * f, step.x * f, y * f, z * f, nv, m);
          },
          nullptr, out + (size_t(k) * size_t(ny) + size_t(j)) * size_t(nx), size_t(nx));
    }
}

void Fractal::eval2(const float* x, const float* y, const float* g, float* out, size_t n) const {
  float qx[kChunk], qy[kChunk];
  evaluate_batch(
      [&](size_t c0, size_t m, float s, float* nv) {
        for (size_t i = 0; i < m; ++i) {
          qx[i] = x[c0 + i] * m_frequency * s;
          qy[i] = y[c0 + i] * m_frequency * s;
        }
        m_perlin.noise2(qx, qy, nv, m);
      },
      g, out, n);
}

float turbulence(const Perlin& perlin, const Vec3f& p, int octaves) {
  float sum = 0.0f, scale = 1.0f;
  for (int i = 0; i < octaves; ++i, scale *= 2.0f)
    sum += std::fabs(perlin.noise3(p.x * scale, p.y * scale, p.z * scale)) / scale;
  return sum;
}

Vec3f vector_noise(const Perlin& perlin, const Vec3f& p) {
  return {perlin(p + kDecorrelate[0]), perlin(p + kDecorrelate[1]), perlin(p + kDecorrelate[2])};
}

Vec3f vector_turbulence(const Perlin& perlin, const Vec3f& p, int octaves) {
  return {turbulence(perlin, p + kDecorrelate[0], octaves), turbulence(perlin, p + kDecorrelate[1], octaves),
          turbulence(perlin, p + kDecorrelate[2], octaves)};
}

}  // namespace wg::noise

namespace wg::noise {

namespace {
Interval operator+(Interval a, Interval b) { return {a.lo + b.lo, a.hi + b.hi}; }
Interval operator*(Interval a, Interval b) {
  const double c[4] = {a.lo * b.lo, a.lo * b.hi, a.hi * b.lo, a.hi * b.hi};
  return {*std::min_element(c, c + 4), *std::max_element(c, c + 4)};
}
Interval scaled(Interval a, double s) { return a * Interval{s, s}; }
Interval abs_of(Interval a) {
  if (a.lo >= 0) return a;
  if (a.hi <= 0) return {-a.hi, -a.lo};
  return {0.0, std::max(-a.lo, a.hi)};
}
Interval min_with(Interval a, double m) { return {std::min(a.lo, m), std::min(a.hi, m)}; }
Interval clamp_to(Interval a, double lo, double hi) { return {std::clamp(a.lo, lo, hi), std::clamp(a.hi, lo, hi)}; }
}  // namespace

static Interval fractal_bound_exact(const FractalParams& params, const std::vector<float>& w, Interval g, double nb);

Interval fractal_bound(const FractalParams& params, const std::vector<float>& w, Interval g, double nb) {
  // float evaluation may round past the exact bound: widen it a little
  const Interval b = fractal_bound_exact(params, w, g, nb);
  const double pad = 1e-4 * std::max(std::fabs(b.lo), std::fabs(b.hi)) + 1e-6;
  return {b.lo - pad, b.hi + pad};
}

static Interval fractal_bound_exact(const FractalParams& params, const std::vector<float>& w, Interval g, double nb) {
  const Interval noise{-nb, nb};
  const Interval off{params.offset, params.offset};
  const int n = params.octaves;
  switch (params.kind) {
    case FractalKind::Fbm: {
      double s = 0;
      for (int i = 0; i < n; ++i) s += double(w[size_t(i)]) * nb;
      return {-s, s};
    }
    case FractalKind::Multifractal: {
      Interval v{1, 1};
      for (int i = 0; i < n; ++i) v = v * scaled(noise + off + g, double(w[size_t(i)]));
      return v;
    }
    case FractalKind::HybridMultifractal: {
      Interval signal = scaled(noise + off + g, double(w[0]));
      Interval result = signal, weight = signal;
      for (int i = 1; i < n; ++i) {
        weight = min_with(weight, 1.0);
        signal = scaled(noise + off + g, double(w[size_t(i)]));
        result = result + weight * signal;
        weight = weight * signal;
      }
      return result;
    }
    case FractalKind::RidgedMultifractal: {
      Interval s = off + g + scaled(abs_of(noise), -1.0);
      s = s * s;
      Interval result = s;
      for (int i = 1; i < n; ++i) {
        const Interval weight = clamp_to(scaled(s, params.gain), 0.0, 1.0);
        s = off + g + scaled(abs_of(noise), -1.0);
        s = s * s * weight;
        result = result + scaled(s, double(w[size_t(i)]));
      }
      return result;
    }
    case FractalKind::HeteroTerrain: {
      Interval v = off + g + noise;
      for (int i = 1; i < n; ++i) v = v + scaled(noise + off + g, double(w[size_t(i)])) * v;
      return v;
    }
  }
  return {};
}

}  // namespace wg::noise
