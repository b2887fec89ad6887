#include "tissuetrack/evaluation/error_stats.hpp"

#include <algorithm>
#include <cmath>

namespace tt::evaluation {

ErrorSummary ErrorSamples::summary(double scale) const {
  ErrorSummary s;
  s.count = values_.size();
  if (values_.empty()) return s;
  std::vector<double> v = values_;
  std::sort(v.begin(), v.end());
  double sum = 0.0;
  for (const double x : v) sum += x;
  s.mean = sum / static_cast<double>(v.size());
  double sq = 0.0;
  for (const double x : v) sq += (x - s.mean) * (x - s.mean);
  s.sd = std::sqrt(sq / static_cast<double>(v.size()));
  const auto at = [&](double q) {
    const double pos = q * static_cast<double>(v.size() - 1);
    const auto lo = static_cast<std::size_t>(std::floor(pos));
    const auto hi = std::min(v.size() - 1, lo + 1);
    return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
  };
  s.median = at(0.5);
  s.p95 = at(0.95);
  s.max = v.back();
  s.mean *= scale;
  s.sd *= scale;
  s.median *= scale;
  s.p95 *= scale;
  s.max *= scale;
  return s;
}

}  // namespace tt::evaluation
