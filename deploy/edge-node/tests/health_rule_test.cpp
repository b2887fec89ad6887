// The node's health rule (decision 0601): which events make it SAFE or DEGRADED, and for how long.
#include <gtest/gtest.h>

#include "tissuetrack/edge_node/health_rule.hpp"

namespace {

using tt::edge_node::HealthEvents;
using tt::edge_node::HealthState;
using tt::edge_node::health_state;

constexpr std::int64_t kWindowNs = 1'000'000'000;
constexpr std::int64_t kNowNs = 50'000'000'000;

HealthState state_of(const HealthEvents& e, const char*& reason) { return health_state(e, kNowNs, kWindowNs, reason); }

TEST(HealthRule, NothingRecentIsRunningWithoutReason) {
  const char* reason = "unset";
  HealthEvents e;
  e.last_late_frame_ns = kNowNs - kWindowNs;  // exactly one window ago: over
  EXPECT_EQ(state_of(e, reason), HealthState::kRunning);
  EXPECT_STREQ(reason, "");
}

TEST(HealthRule, EachFrameEventDegradesForTheWindow) {
  const auto check = [](std::int64_t HealthEvents::*field, const char* expected) {
    HealthEvents e;
    e.*field = kNowNs - kWindowNs + 1;  // still inside the window
    const char* reason = "";
    EXPECT_EQ(state_of(e, reason), HealthState::kDegraded) << expected;
    EXPECT_STREQ(reason, expected);
    e.*field = kNowNs - kWindowNs;
    EXPECT_EQ(state_of(e, reason), HealthState::kRunning) << expected;
  };
  check(&HealthEvents::last_late_frame_ns, "frames late or dropped");
  check(&HealthEvents::last_dropped_frame_ns, "frames late or dropped");
  check(&HealthEvents::last_no_pose_ns, "no pose");
  check(&HealthEvents::last_unsettled_ns, "FEM unsettled");
}

TEST(HealthRule, CameraAndFemFailuresAreSafeAndOutrankDegraded) {
  HealthEvents e;
  e.last_late_frame_ns = kNowNs;
  e.last_unsettled_ns = kNowNs;
  const char* reason = "";
  e.fem_invalid = true;
  EXPECT_EQ(state_of(e, reason), HealthState::kSafe);
  EXPECT_STREQ(reason, "FEM invalid");
  e.camera_lost = true;
  EXPECT_EQ(state_of(e, reason), HealthState::kSafe);
  EXPECT_STREQ(reason, "camera lost");
  e.camera_failed = true;
  EXPECT_EQ(state_of(e, reason), HealthState::kSafe);
  EXPECT_STREQ(reason, "camera failed");
}

}  // namespace
