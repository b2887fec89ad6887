#pragma once
// The four force levels shown to the surgeon, and "unknown". Header-only (target
// tissuetrack::labelling_level), so that the publisher carries the level as it is without linking
// the labelling code; the one mapping onto the wire is the publisher's.
#include <array>
#include <cstddef>
#include <cstdint>

namespace tt::labelling {

inline constexpr std::size_t kLevelCount = 4;

enum class Level : std::uint8_t {
  kRiskFree = 0,       // green
  kMinimalRisk = 1,    // yellow
  kPotentialRisk = 2,  // orange
  kRisk = 3,           // red
  kUnknown = 4,        // no colour: the system cannot tell (see UnknownReason)
};

[[nodiscard]] constexpr std::size_t level_index(Level l) noexcept { return static_cast<std::size_t>(l); }

// The one palette of the levels on a screen, blue-green-red (OpenCV's order): the console and the
// node's overlays and plot show the same colours. Grey for unknown.
[[nodiscard]] constexpr std::array<std::uint8_t, 3> level_display_bgr(Level l) noexcept {
  switch (l) {
    case Level::kRiskFree: return {60, 180, 60};
    case Level::kMinimalRisk: return {0, 220, 255};
    case Level::kPotentialRisk: return {0, 140, 255};
    case Level::kRisk: return {40, 40, 230};
    case Level::kUnknown: break;
  }
  return {150, 150, 150};
}

}  // namespace tt::labelling
