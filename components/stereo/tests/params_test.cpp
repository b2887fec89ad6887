// Bad parameters fail at configure (or solve, for the images) with a message naming the field.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>

#include "tissuetrack/stereo/deformation_recovery.hpp"

using namespace tt::stereo;

namespace {
void expect_invalid(const std::function<void()>& f, const std::string& needle) {
  try {
    f();
    ADD_FAILURE() << "no exception; expected one naming '" << needle << "'";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("expected"), std::string::npos) << e.what();
  }
}
RecoveryConfig good() {
  RecoveryConfig c;
  c.image_size = cv::Size(128, 96);
  c.roi = Roi{16, 16, 96, 64};
  c.spacing_px = 16.0;
  c.levels = c.warm_levels = 2;
  return c;
}
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

TEST(StereoParams, ConfigureRejectsBadValues) {
  DeformationRecovery r;
  auto with = [&](auto edit) {
    return [&r, edit] {
      RecoveryConfig c = good();
      edit(c);
      r.configure(c);
    };
  };
  expect_invalid(with([](RecoveryConfig& c) { c.spacing_px = 0.0; }), "spacing_px");
  expect_invalid(with([](RecoveryConfig& c) { c.spacing_px = -4.0; }), "spacing_px");
  expect_invalid(with([](RecoveryConfig& c) { c.spacing_px = kNaN; }), "spacing_px");
  expect_invalid(with([](RecoveryConfig& c) { c.roi.width_px = 0; }), "roi");
  expect_invalid(with([](RecoveryConfig& c) { c.roi = Roi{100, 16, 96, 64}; }), "roi");
  expect_invalid(with([](RecoveryConfig& c) { c.levels = 0; }), "levels");
  expect_invalid(with([](RecoveryConfig& c) { c.levels = 5; }), "levels");  // ROI too small for 5
  expect_invalid(with([](RecoveryConfig& c) { c.warm_levels = 3; }), "warm_levels");
  expect_invalid(with([](RecoveryConfig& c) { c.finest_stride = 0; }), "finest_stride");
  expect_invalid(with([](RecoveryConfig& c) { c.warm_max_iterations = 0; }), "warm_max_iterations");
  expect_invalid(with([](RecoveryConfig& c) { c.threads = 0; }), "threads");
  expect_invalid(with([](RecoveryConfig& c) { c.threads = 9; }), "threads");
  expect_invalid(with([](RecoveryConfig& c) { c.cost.tukey_c = kNaN; }), "tukey_c");
  expect_invalid(with([](RecoveryConfig& c) { c.cost.gamma = -1; }), "gamma");
  expect_invalid(with([](RecoveryConfig& c) { c.cost.phi = kNaN; }), "phi");
  expect_invalid(with([](RecoveryConfig& c) { c.cost.tau = 1.5; }), "tau");
  expect_invalid(with([](RecoveryConfig& c) { c.cost.barrier_weight = -1; }), "barrier_weight");
  expect_invalid(with([](RecoveryConfig& c) { c.lm.max_iterations = 0; }), "max_iterations");
  expect_invalid(with([](RecoveryConfig& c) { c.initial_disparity_px = kNaN; }), "initial_disparity_px");
  expect_invalid(with([](RecoveryConfig& c) { c.image_size = cv::Size(0, 96); }), "image_size");
  EXPECT_NO_THROW(with([](RecoveryConfig&) {})());
}

TEST(StereoParams, SolveRejectsImagesThatDoNotMatch) {
  DeformationRecovery r;
  r.configure(good());
  const cv::Mat ok(96, 128, CV_8U, cv::Scalar(100));
  expect_invalid([&] { r.solve(ok, cv::Mat(97, 128, CV_8U, cv::Scalar(1))); }, "moving image is 128x97");
  expect_invalid([&] { r.solve(cv::Mat(96, 120, CV_8U, cv::Scalar(1)), ok); }, "reference image is 120x96");
  expect_invalid([&] { r.solve(ok, cv::Mat(96, 128, CV_16U, cv::Scalar(1))); }, "moving image has OpenCV type");
  expect_invalid([&] { r.solve(ok, ok, cv::Mat(10, 10, CV_8U, cv::Scalar(0))); }, "exclude_reference mask");
  expect_invalid([&] { r.solve(ok, ok, cv::Mat(), cv::Mat(96, 128, CV_32F, cv::Scalar(0))); }, "exclude_moving mask");
  EXPECT_NO_THROW(r.solve(ok, ok));
}

TEST(StereoParams, LatticeRejectsEmptyRoiAndBadSpacing) {
  expect_invalid([] { BsplineLattice(Roi{0, 0, 0, 10}, 8.0); }, "roi is empty");
  expect_invalid([] { BsplineLattice(Roi{0, 0, 10, 10}, 0.0); }, "spacing_px");
  expect_invalid([] { BsplineLattice(Roi{0, 0, 10, 10}, kNaN); }, "spacing_px");
}

TEST(StereoParams, CostParamsChangeKeepsTheSubdivision) {
  DeformationRecovery r;
  r.configure(good());
  CostParams p;
  p.penalty_subdivision = 3;
  expect_invalid([&] { r.set_cost_params(p); }, "penalty_subdivision");
  p = CostParams{};
  p.phi = 0.0;
  EXPECT_NO_THROW(r.set_cost_params(p));
}
