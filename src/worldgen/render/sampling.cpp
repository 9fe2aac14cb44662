#include <worldgen/render/sampling.h>

#include <algorithm>

namespace wg::render {

Distribution1D::Distribution1D(const std::vector<float>& weights) : m_func(weights), m_cdf(weights.size() + 1, 0.0f) {
  const size_t n = m_func.size();
  double sum = 0.0;
  for (size_t i = 0; i < n; ++i) {
    m_func[i] = std::max(m_func[i], 0.0f);
    sum += double(m_func[i]);
  }
  if (sum <= 0.0) {
    std::fill(m_func.begin(), m_func.end(), 1.0f);
    sum = double(n);
  }
  m_integral = float(sum / double(n));
  double acc = 0.0;
  for (size_t i = 0; i < n; ++i) {
    acc += double(m_func[i]);
    m_cdf[i + 1] = float(acc / sum);
  }
  m_cdf[n] = 1.0f;
}

float Distribution1D::sample(float u, float& pdf, size_t& bin) const {
  const size_t n = m_func.size();
  // the last bin whose cdf is ≤ u
  const auto it = std::upper_bound(m_cdf.begin(), m_cdf.end(), u);
  bin = size_t(std::clamp<std::ptrdiff_t>(it - m_cdf.begin() - 1, 0, std::ptrdiff_t(n) - 1));
  const float width = m_cdf[bin + 1] - m_cdf[bin];
  const float du = width > 0.0f ? (u - m_cdf[bin]) / width : 0.5f;
  pdf = m_func[bin] / m_integral;
  // in double, then kept inside the bin: (bin + du)/n in float can round onto the next bin's edge
  const float x = float((double(bin) + double(std::clamp(du, 0.0f, 1.0f))) / double(n));
  const float hi = std::nextafter(float(double(bin + 1) / double(n)), 0.0f);
  return std::clamp(x, float(double(bin) / double(n)), hi);
}

float Distribution1D::pdf(float x) const {
  const size_t n = m_func.size();
  const size_t bin = std::min(size_t(std::max(x, 0.0f) * float(n)), n - 1);
  return m_func[bin] / m_integral;
}

Distribution2D::Distribution2D(const std::vector<float>& weights, size_t nu, size_t nv) {
  std::vector<float> marginal(nv);
  m_conditional.reserve(nv);
  for (size_t v = 0; v < nv; ++v) {
    m_conditional.emplace_back(std::vector<float>(weights.begin() + std::ptrdiff_t(v * nu), weights.begin() + std::ptrdiff_t((v + 1) * nu)));
    double row = 0.0;
    for (size_t u = 0; u < nu; ++u) row += double(std::max(weights[v * nu + u], 0.0f));
    marginal[v] = float(row / double(nu));
  }
  m_marginal = Distribution1D(marginal);
}

void Distribution2D::sample(float u1, float u2, float& u, float& v, float& pdf) const {
  float pv, pu;
  size_t row, col;
  v = m_marginal.sample(u2, pv, row);
  u = m_conditional[row].sample(u1, pu, col);
  pdf = pv * pu;
}

float Distribution2D::pdf(float u, float v) const {
  const size_t nv = m_conditional.size();
  const size_t row = std::min(size_t(std::max(v, 0.0f) * float(nv)), nv - 1);
  return m_marginal.pdf(v) * m_conditional[row].pdf(u);
}

}  // namespace wg::render
