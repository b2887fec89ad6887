#pragma once
// A small FEM press shared by the FEM-feature tests: a kidney-material block on a fixed support,
// pressed at the top centre by a set of driven nodes.
#include <cmath>
#include <vector>

#include "tissuetrack/fem/stepper.hpp"
#include "tissuetrack/fem/structured_mesh.hpp"

namespace tt::labelling::testing {

struct PressScene {
  fem::Model model = fem::build_model("block", fem::box_mesh({0.03, 0.03, 0.015}, 6, 6, 3),
                                      fem::Material{"kidney", 1000.0, 1500.0, 0.45}, {});
  std::vector<std::int32_t> support;
  std::vector<std::int32_t> driven;
  fem::Stepper stepper;
  int driven_set = -1;

  PressScene() {
    for (std::size_t i = 0; i < model.mesh.nodes_m.size(); ++i) {
      const auto& x = model.mesh.nodes_m[i];
      if (x.z() < 1e-9) support.push_back(static_cast<std::int32_t>(i));
      if (x.z() > 0.015 - 1e-9 && std::fabs(x.x() - 0.015) < 0.006 && std::fabs(x.y() - 0.015) < 0.006) {
        driven.push_back(static_cast<std::int32_t>(i));
      }
    }
    fem::StepperConfig cfg;
    cfg.threads = 1;
    cfg.ramp_steps = 20;
    cfg.sets = {{"support", support.size()}, {"keypoints", driven.size()}};
    stepper.configure(model, cfg);
    driven_set = stepper.set_index("keypoints");
    (void)stepper.fix_at_rest(stepper.set_index("support"), support, fem::kAllAxes);
  }

  // Presses the driven nodes down by depth_m and steps until settled; returns whether it settled.
  bool press(double depth_m) {
    std::vector<fem::NodeTarget> t;
    for (auto n : driven) {
      t.push_back({n, (model.mesh.nodes_m[static_cast<std::size_t>(n)] - Eigen::Vector3d(0, 0, depth_m)).cast<float>(), fem::kAxisZ});
    }
    if (stepper.set_targets(driven_set, t) != fem::TargetStatus::kOk) return false;
    for (int i = 0; i < 400; ++i) {
      if (!stepper.step_n(25)) return false;
      if (i > 4 && stepper.stats().residual < 1e-4) return true;
    }
    return false;
  }
};

}  // namespace tt::labelling::testing
