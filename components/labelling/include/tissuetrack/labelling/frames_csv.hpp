#pragma once
// A plain-text table of per-frame tracker outputs with the true force: the exchange format between
// whatever produced the tracked FEM state (the offline tracker, a test, another tool) and
// `tissuetrack labels train/evaluate`. Offline only.
//
// Header line (exact, comma separated), then one line per frame in time order:
//   timestamp_ns,pose_valid,fem_valid,fem_settled,correspondences,force_n,depth_m,von_mises_pa,strain_energy_j,true_force_n
// Flags are 0 or 1; FEM quantities may be "nan" on frames whose state is not valid; lines starting
// with '#' are comments. A comment "# tissue: NAME" before the header says what tissue the frames
// were tracked as (Sequence::tissue); `labels` refuses tables of another tissue than the model's.
#include <filesystem>
#include <string>
#include <vector>

#include "tissuetrack/labelling/trainer.hpp"

namespace tt::labelling {

inline constexpr const char* kFramesCsvHeader =
    "timestamp_ns,pose_valid,fem_valid,fem_settled,correspondences,force_n,depth_m,von_mises_pa,strain_energy_j,true_force_n";

// Throws std::runtime_error naming file and line for unreadable files, a wrong header, a malformed
// value or timestamps that go backwards.
Sequence read_frames_csv(const std::filesystem::path& file);
void write_frames_csv(const Sequence& sequence, const std::filesystem::path& file);

// FeatureSource over a list of frames tables (one sequence per file).
class FramesCsvSource final : public FeatureSource {
 public:
  explicit FramesCsvSource(std::vector<std::filesystem::path> files) : files_(std::move(files)) {}
  std::vector<Sequence> load() override;
  [[nodiscard]] std::string describe() const override;

 private:
  std::vector<std::filesystem::path> files_;
};

}  // namespace tt::labelling
