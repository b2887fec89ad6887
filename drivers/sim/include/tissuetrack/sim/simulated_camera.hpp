#pragma once
// What the simulated RGB-D camera (SimSource) and the simulated stereo endoscope (StereoSimSource)
// share: one simulation of a scene that each read() steps, with its pacing, counters and last
// error, the truth of the last frame and the robot's kinematics (found by the recorder with
// dynamic_cast on the source). `Source` is the frame interface they deliver through
// (frame::FrameSource, frame::StereoSource); each camera adds open(), its geometry and read().
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "tissuetrack/frame/frame_source.hpp"
#include "tissuetrack/frame/stereo_frame.hpp"
#include "tissuetrack/recording/tool_file.hpp"
#include "tissuetrack/recording/truth.hpp"
#include "tissuetrack/sim/scene.hpp"

namespace tt::sim {

struct Simulation;  // src/simulation.hpp

template <typename Source>
class SimulatedCamera : public Source, public recording::TruthProvider, public recording::KinematicsProvider {
 public:
  ~SimulatedCamera() override;

  void start() override;
  void stop() noexcept override {}  // nothing runs between reads
  [[nodiscard]] frame::SourceHealth health() const noexcept override;
  [[nodiscard]] std::string describe() const override { return name_; }

  [[nodiscard]] recording::TruthInfo truth_info() const override;
  [[nodiscard]] const recording::TruthFrame& last_truth() const override;
  [[nodiscard]] std::filesystem::path board_file() const override;
  [[nodiscard]] std::optional<recording::ToolGeometry> tool_geometry() const override;

  [[nodiscard]] const Scene& scene() const;
  [[nodiscard]] int frame_count() const;

 protected:
  explicit SimulatedCamera(std::string name);

  // SimSource makes it when constructed, StereoSimSource in open() (rendering nothing itself).
  std::unique_ptr<Simulation> sim_;

 private:
  std::string name_;  // "sim:SCENE", "sim-stereo:SCENE"
};

extern template class SimulatedCamera<frame::FrameSource>;
extern template class SimulatedCamera<frame::StereoSource>;

}  // namespace tt::sim
