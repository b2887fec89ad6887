#pragma once
// The versioned binary model file written by `tissuetrack prepare` and read by the tracker.
//
// Layout (little endian): 8-byte magic "TTMODEL\0", u32 format version, u32 reserved (0),
// u64 payload size, u64 FNV-1a-64 of the payload, then the payload. A file with another magic or
// version, a size that does not match, or a bad checksum is refused with a message naming it.
// Offline/start-up only; not real-time safe.
#include <cstdint>
#include <filesystem>

#include "tissuetrack/fem/model.hpp"

namespace tt::fem {

inline constexpr std::uint32_t kModelFileVersion = 2;  // 2: the material law

void save_model(const std::filesystem::path& file, const Model& model);
Model load_model(const std::filesystem::path& file);

}  // namespace tt::fem
