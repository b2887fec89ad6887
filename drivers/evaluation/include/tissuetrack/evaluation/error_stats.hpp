#pragma once
// Summary statistics of error samples (vertex, target, pose errors). Offline only.
#include <cstddef>
#include <algorithm>
#include <cmath>
#include <vector>

namespace tt::evaluation {

struct ErrorSummary {
  std::size_t count = 0;
  double mean = 0.0;
  double sd = 0.0;      // population standard deviation
  double median = 0.0;
  double p95 = 0.0;
  double max = 0.0;
};

// Keeps every sample (the medians need them); summary() sorts a copy.
class ErrorSamples {
 public:
  void add(double v) { values_.push_back(v); }
  void append(const ErrorSamples& other) { values_.insert(values_.end(), other.values_.begin(), other.values_.end()); }
  [[nodiscard]] std::size_t size() const noexcept { return values_.size(); }
  [[nodiscard]] ErrorSummary summary(double scale = 1.0) const;  // every figure multiplied by scale
  // Root mean square and largest magnitude of the samples (signed errors); 0 when empty.
  [[nodiscard]] double rms() const noexcept {
    double sum = 0.0;
    for (const double v : values_) sum += v * v;
    return values_.empty() ? 0.0 : std::sqrt(sum / static_cast<double>(values_.size()));
  }
  [[nodiscard]] double max_abs() const noexcept {
    double m = 0.0;
    for (const double v : values_) m = std::max(m, std::abs(v));
    return m;
  }

 private:
  std::vector<double> values_;
};

}  // namespace tt::evaluation
