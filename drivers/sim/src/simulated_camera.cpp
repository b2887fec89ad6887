#include "tissuetrack/sim/simulated_camera.hpp"

#include "simulation.hpp"

namespace tt::sim {

template <typename Source>
SimulatedCamera<Source>::SimulatedCamera(std::string name) : name_(std::move(name)) {}

template <typename Source>
SimulatedCamera<Source>::~SimulatedCamera() = default;

template <typename Source>
void SimulatedCamera<Source>::start() {
  if (!sim_) throw frame::SourceError(name_ + ": start() before a successful open()");
  sim_->start();
}

template <typename Source>
frame::SourceHealth SimulatedCamera<Source>::health() const noexcept {
  return sim_ ? sim_->health() : frame::SourceHealth{};
}

template <typename Source>
recording::TruthInfo SimulatedCamera<Source>::truth_info() const {
  return sim_->info;
}

template <typename Source>
const recording::TruthFrame& SimulatedCamera<Source>::last_truth() const {
  return sim_->truth;
}

template <typename Source>
std::filesystem::path SimulatedCamera<Source>::board_file() const {
  return sim_->scene.board_file;
}

template <typename Source>
std::optional<recording::ToolGeometry> SimulatedCamera<Source>::tool_geometry() const {
  return sim_->tool_geometry();
}

template <typename Source>
const Scene& SimulatedCamera<Source>::scene() const {
  return sim_->scene;
}

template <typename Source>
int SimulatedCamera<Source>::frame_count() const {
  return sim_->frames;
}

template class SimulatedCamera<frame::FrameSource>;
template class SimulatedCamera<frame::StereoSource>;

}  // namespace tt::sim
