#include "fogslam_rbpf/resampling.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace fogslam_rbpf {

std::vector<double> NormalizeLogWeights(const std::vector<double>& lw, double temperature) {
  if (lw.empty()) return {};
  const double mx = *std::max_element(lw.begin(), lw.end());
  std::vector<double> w(lw.size());
  double sum = 0.0;
  for (size_t i = 0; i < lw.size(); ++i) {
    w[i] = std::exp((lw[i] - mx) / temperature);
    sum += w[i];
  }
  for (double& v : w) v /= sum;
  return w;
}

double EffectiveSampleSize(const std::vector<double>& w) {
  double s = 0.0;
  for (double v : w) s += v * v;
  return s > 0.0 ? 1.0 / s : 0.0;
}

std::vector<int> SystematicResample(const std::vector<double>& w, double u0) {
  if (w.empty()) throw std::invalid_argument("SystematicResample: no weights");
  const int n = static_cast<int>(w.size());
  std::vector<int> parents(n);
  double cum = w[0];
  int i = 0;
  for (int k = 0; k < n; ++k) {
    const double target = (u0 + k) / n;
    while (target > cum && i < n - 1) cum += w[++i];
    parents[k] = i;
  }
  return parents;
}

}  // namespace fogslam_rbpf
