#pragma once
// ParaView-readable XML UnstructuredGrid (.vtu, ASCII) for tetrahedral meshes and their fields.
// Offline/diagnostic output; not real-time safe.
#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace tt::fem {

// One named field: `components` values per point (or cell), interleaved.
struct VtuField {
  std::string name;
  int components = 1;
  std::vector<double> values;
};

// Throws ModelError if a field has the wrong size, an index is out of range or the file cannot be
// written.
void write_vtu(const std::filesystem::path& file, std::span<const Eigen::Vector3d> nodes_m,
               std::span<const std::array<std::int32_t, 4>> tets,
               const std::vector<VtuField>& point_data = {},
               const std::vector<VtuField>& cell_data = {});

}  // namespace tt::fem
