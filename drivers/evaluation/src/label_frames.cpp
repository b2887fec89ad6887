#include "tissuetrack/evaluation/label_frames.hpp"

#include <cstdio>
#include <stdexcept>

#include "tissuetrack/fem/material_library.hpp"
#include "tissuetrack/fem/prepare.hpp"
#include "tissuetrack/labelling/fem_features.hpp"

namespace tt::evaluation {

labelling::LabelInput label_input(const tracking::FrameSummary& s, const tracking::Tracker& tracker,
                                  std::int64_t timestamp_ns) noexcept {
  labelling::LabelInput in;
  in.timestamp_ns = timestamp_ns;
  in.pose_valid = s.pose_status == pose::PoseStatus::kValid;
  const fem::Stepper& stepper = tracker.stepper();
  in.fem_valid = s.outcome != tracking::FrameOutcome::kFemInvalid && stepper.stats().valid;
  in.fem_settled = s.outcome == tracking::FrameOutcome::kTracked && s.settled;
  in.correspondences = s.outcome == tracking::FrameOutcome::kTracked ? static_cast<std::int32_t>(s.targets) : 0;
  if (in.fem_valid) in.fem = labelling::fem_quantities(stepper, tracker.keypoint_set(), tracker.target_nodes());
  return in;
}

RecordingFeatureSource::RecordingFeatureSource(std::shared_ptr<const fem::Model> model,
                                               std::vector<std::filesystem::path> recordings, TrackOptions options,
                                               bool progress)
    : model_(std::move(model)), recordings_(std::move(recordings)), options_(std::move(options)), progress_(progress) {
  if (!model_) throw std::invalid_argument("RecordingFeatureSource: no model");
}

std::vector<labelling::Sequence> RecordingFeatureSource::load() {
  std::vector<labelling::Sequence> out;
  reports_.clear();
  for (const auto& dir : recordings_) {
    if (!recording::TruthReader::present(dir)) {
      throw std::runtime_error(dir.string() + ": no truth/ (training and evaluation need the true tool force)");
    }
    labelling::Sequence seq;
    seq.name = dir.string();
    TrackReport rep = run_tracker(*model_, dir, options_, [&](const FrameView& v) {
      if (!v.truth) return;  // a frame without truth cannot be scored
      labelling::TruthFrame tf;
      tf.input = label_input(v.summary, v.tracker, static_cast<std::int64_t>(std::llround(v.frame.stamp_s * 1e9)));
      tf.true_force_n = v.errors.true_force_n;
      seq.frames.push_back(tf);
    });
    if (progress_) {
      const ErrorSummary e = rep.vertex_m.summary(1e3);
      std::fprintf(stderr, "  %s: %zu frames (%zu tracked), vertex error mean %.3f mm, max %.3f mm\n", dir.string().c_str(),
                   rep.counts.frames, rep.tracked, e.mean, e.max);
    }
    reports_.push_back(std::move(rep));
    out.push_back(std::move(seq));
  }
  return out;
}

std::string RecordingFeatureSource::describe() const {
  std::string s = "tracker on " + std::to_string(recordings_.size()) + " recordings (model " + model_->id + ")";
  return s;
}

fem::Model prepare_phantom_model(const std::string& name, const std::filesystem::path& config_dir) {
  fem::PrepareOptions prep = fem::load_prepare_options(config_dir);
  prep.material = fem::load_material(name, config_dir);
  prep.id = name;
  return fem::prepare_model(config_dir / "phantoms" / (name + ".off"), prep);
}

}  // namespace tt::evaluation
