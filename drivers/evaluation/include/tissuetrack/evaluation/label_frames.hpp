#pragma once
// The labeller's per-frame input from the tracker, and recordings with truth/ as training and
// evaluation sequences for label models (tracker run offline, true force from truth/tool_force).
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "tissuetrack/evaluation/recording_run.hpp"
#include "tissuetrack/labelling/labeller.hpp"
#include "tissuetrack/labelling/trainer.hpp"

namespace tt::evaluation {

// What the labeller needs from a processed frame: upstream validity and the FEM quantities of the
// tracker's state (labelling::fem_quantities over the frame's driven keypoints). Real-time safe:
// noexcept, no allocation.
[[nodiscard]] labelling::LabelInput label_input(const tracking::FrameSummary& summary, const tracking::Tracker& tracker,
                                                std::int64_t timestamp_ns) noexcept;

// One sequence per recording. Every recording must have truth/ (the true force); throws naming
// the recording otherwise. The tracker reports of the last load() stay available.
class RecordingFeatureSource final : public labelling::FeatureSource {
 public:
  RecordingFeatureSource(std::shared_ptr<const fem::Model> model, std::vector<std::filesystem::path> recordings,
                         TrackOptions options, bool progress = false);
  std::vector<labelling::Sequence> load() override;
  [[nodiscard]] std::string describe() const override;
  [[nodiscard]] const std::vector<TrackReport>& reports() const noexcept { return reports_; }

 private:
  std::shared_ptr<const fem::Model> model_;
  std::vector<std::filesystem::path> recordings_;
  TrackOptions options_;
  bool progress_ = false;
  std::vector<TrackReport> reports_;
};

// The tracker-sized model of a phantom, prepared as the simulator prepares it:
// <config_dir>/phantoms/<name>.off meshed with <config_dir>/prepare.yaml and material <name>.
fem::Model prepare_phantom_model(const std::string& name, const std::filesystem::path& config_dir);

}  // namespace tt::evaluation
