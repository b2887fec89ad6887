#include "tissuetrack/console/display_rules.hpp"

#include <gtest/gtest.h>

namespace tt::console {
namespace {

TEST(ConsoleDisplacementScale, AnElevenMillimetrePressIsNotSaturated) {
  DisplacementScale s;
  s.observe(0.011);
  EXPECT_GT(s.max_m(), 0.011);
  EXPECT_LE(s.max_m(), 0.015);  // still resolves the press: not a scale of metres
  EXPECT_NEAR(s.tick_m(), 0.002, 1e-12);
}

TEST(ConsoleDisplacementScale, FollowsTheLargestDisplacementAndKeepsItForTheModel) {
  DisplacementScale s;
  EXPECT_NEAR(s.max_m(), 0.0012, 1e-9);  // at rest: about a millimetre, not a flood of colour
  s.observe(0.0043);
  EXPECT_NEAR(s.max_m(), 0.005, 1e-12);
  s.observe(0.001);  // the press released: colours keep their meaning
  EXPECT_NEAR(s.max_m(), 0.005, 1e-12);
  s.reset();  // a new model
  s.observe(0.0004);
  EXPECT_LT(s.max_m(), 0.002);
}

TEST(ConsoleDisplacementScale, NiceStepsAreOneTwoFive) {
  EXPECT_NEAR(nice_step(0.011), 0.002, 1e-12);
  EXPECT_NEAR(nice_step(4.3), 1.0, 1e-12);
  EXPECT_NEAR(nice_step(25.0), 5.0, 1e-12);
  EXPECT_NEAR(nice_ceiling(25.0), 30.0, 1e-9);
  EXPECT_LE(nice_ceiling(0.011) / nice_step(0.011), 7.0);
}

TEST(ConsoleBanner, StaleWinsAndAlwaysHasAReason) {
  LevelState s;
  s.stale = true;
  s.stale_reason = "liveliness lost";
  s.level = 4;
  Banner b = banner_for(s);
  EXPECT_EQ(b.kind, BannerKind::kStale);
  EXPECT_EQ(b.title, "STALE");
  EXPECT_EQ(b.reason, "liveliness lost");
  s.stale_reason.clear();
  EXPECT_FALSE(banner_for(s).reason.empty());
}

TEST(ConsoleBanner, UnknownCarriesTheNodesReasonAndKnownLevelsShowNone) {
  LevelState s;
  s.stale = false;
  s.level = 0;
  s.level_reason = "no label model";
  const Banner b = banner_for(s);
  EXPECT_EQ(b.kind, BannerKind::kUnknown);
  EXPECT_EQ(b.reason, "no label model");
  for (int level = 1; level <= 4; ++level) {
    s.level = level;
    EXPECT_EQ(banner_for(s).kind, BannerKind::kNone) << level;
  }
  EXPECT_EQ(shown_level(s), 4);
  s.stale = true;
  EXPECT_EQ(shown_level(s), 0);
}

TEST(ConsoleAlarmFlash, FlashesOnAChangeToOrangeOrRedThenStops) {
  AlarmFlash a;
  constexpr std::int64_t s = 1'000'000'000;
  EXPECT_FALSE(a.observe(1, 0));
  EXPECT_EQ(a.border_level(0), 0);
  EXPECT_FALSE(a.observe(2, 1 * s));
  EXPECT_EQ(a.border_level(1 * s), 0);  // yellow is no alarm
  EXPECT_TRUE(a.observe(3, 2 * s));
  EXPECT_EQ(a.border_level(2 * s), 3);
  EXPECT_EQ(a.border_level(2 * s + AlarmFlash::kPeriodNs * 3 / 4), 0);  // it flashes
  EXPECT_EQ(a.border_level(2 * s + AlarmFlash::kPeriodNs), 3);
  EXPECT_FALSE(a.observe(3, 3 * s));  // staying orange does not restart it
  EXPECT_EQ(a.border_level(2 * s + AlarmFlash::kFlashNs), 0);
  EXPECT_TRUE(a.observe(4, 6 * s));  // orange to red is a new alarm
  EXPECT_EQ(a.border_level(6 * s), 4);
  EXPECT_FALSE(a.observe(0, 6 * s + 100));  // stale: the red flash ends at once
  EXPECT_EQ(a.border_level(6 * s + 200), 0);
  EXPECT_TRUE(a.observe(4, 7 * s));  // red again after STALE is an alarm again
}

TEST(ConsoleForceHistory, KeepsTenSecondsAndTheStripShowsEveryBand) {
  ForceHistory h;
  constexpr std::int64_t s = 1'000'000'000;
  for (int i = 0; i <= 20; ++i) h.add(i * s, 0.1F * static_cast<float>(i), 1);
  EXPECT_EQ(h.samples().front().t_ns, 10 * s);
  EXPECT_EQ(h.samples().size(), 11U);
  const LevelThresholds kidney{0.04, 0.14, 0.28};
  EXPECT_NEAR(strip_top_n(kidney, h), 1.1 * 2.0, 1e-6);  // the largest force in view
  ForceHistory quiet;
  quiet.add(0, 0.01F, 1);
  EXPECT_GT(strip_top_n(kidney, quiet), kidney.risk_n);  // the red band is always visible
  EXPECT_GT(strip_top_n(std::nullopt, ForceHistory{}), 0.0);
}

}  // namespace
TEST(HealthView, StaleDataShowsNoCurrentHealthOrLatency) {
  const HealthView fresh = health_view(false, true, 1'000'000'000, 23.4);
  EXPECT_FALSE(fresh.old);
  ASSERT_TRUE(fresh.latency_ms.has_value());
  EXPECT_DOUBLE_EQ(*fresh.latency_ms, 23.4);
  const HealthView stale = health_view(true, true, 1'000'000'000, 23.4);
  EXPECT_TRUE(stale.old) << "a RUNNING report from before the data stopped is not the node's state now";
  EXPECT_FALSE(stale.latency_ms.has_value());
  EXPECT_TRUE(health_view(false, true, kHealthOldAfterNs + 1, 23.4).old);
  EXPECT_FALSE(health_view(true, false, 0, std::nullopt).old) << "no report: nothing to mark old";
}

}  // namespace tt::console
