#pragma once
// Summary statistics of error samples (vertex, target, pose errors). Offline only.
#include <cstddef>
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

 private:
  std::vector<double> values_;
};

}  // namespace tt::evaluation
