// Prints the library's noise at points read from stdin ("x y z" per line), for the Python
// module's bit-for-bit test: per point, in C's %a hex form, the float32 batched Perlin noise
// (one call over all points: SIMD lanes and tail), the double-precision Perlin noise, and the
// float32 batched fBm of the default FractalParams. argv[1]: the seed.
#include <cstdio>
#include <cstdlib>
#include <vector>

#include <worldgen/noise/fractal.h>
#include <worldgen/noise/perlin.h>

int main(int argc, char** argv) {
  const uint64_t seed = argc > 1 ? std::strtoull(argv[1], nullptr, 10) : 0;
  std::vector<double> xd, yd, zd;
  double x, y, z;
  while (std::scanf("%lf %lf %lf", &x, &y, &z) == 3) xd.push_back(x), yd.push_back(y), zd.push_back(z);
  const size_t n = xd.size();
  std::vector<float> xf(xd.begin(), xd.end()), yf(yd.begin(), yd.end()), zf(zd.begin(), zd.end()), p(n), f(n);
  const wg::noise::Perlin perlin(seed);
  perlin.noise3(xf.data(), yf.data(), zf.data(), p.data(), n);
  const wg::noise::Fractal fbm(wg::noise::FractalParams{}, seed);
  fbm.eval3(xf.data(), yf.data(), zf.data(), nullptr, f.data(), n);
  for (size_t i = 0; i < n; ++i) std::printf("%a %a %a\n", double(p[i]), perlin.noise3(xd[i], yd[i], zd[i]), double(f[i]));
  return 0;
}
