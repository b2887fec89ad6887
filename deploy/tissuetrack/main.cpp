// The tissuetrack executable: one binary, one subcommand per job.
#include <cstdio>
#include <exception>
#include <iostream>

#include "command.hpp"
#include "tissuetrack/config/yaml_reader.hpp"

namespace tt::app {

int not_built(const char* name, const char* what) {
  std::fprintf(stderr, "tissuetrack %s: not available in this build (%s)\n", name, what);
  return kExitNotBuilt;
}

}  // namespace tt::app

int main(int argc, char** argv) {
  using namespace tt::app;
  CLI::App root{
      "tissuetrack: real-time soft-tissue deformation, force estimate and risk level from RGB-D "
      "video and a nonlinear finite-element model",
      "tissuetrack"};
  root.set_version_flag("--version", std::string("tissuetrack ") + TT_VERSION);
  root.require_subcommand(1);
  root.fallthrough(false);

  Action action;
  register_run(root, action);
  register_prepare(root, action);
  register_fem(root, action);
  register_record(root, action);
  register_pose(root, action);
  register_track(root, action);
  register_stereo_track(root, action);
  register_labels(root, action);
  register_console(root, action);
  register_check_system(root, action);

  try {
    root.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = root.exit(e);
    return rc == 0 ? kExitOk : kExitUsage;
  }
  if (!action) {
    std::cerr << root.help();
    return kExitUsage;
  }
  try {
    return action();
  } catch (const tt::config::ConfigError& e) {
    std::fprintf(stderr, "tissuetrack: configuration error: %s\n", e.what());
    return kExitUsage;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tissuetrack: error: %s\n", e.what());
    return kExitFailure;
  }
}
