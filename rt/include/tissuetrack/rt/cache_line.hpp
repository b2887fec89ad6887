#pragma once
#include <cstddef>

namespace tt::rt {

// Fixed at 64 bytes rather than std::hardware_destructive_interference_size: GCC warns that the
// latter may differ between compiler flags (an ABI hazard for headers), and 64 is right for the
// x86-64 and ARMv8 cores the edge box uses.
inline constexpr std::size_t kCacheLine = 64;

}  // namespace tt::rt
