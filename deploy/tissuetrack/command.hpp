#pragma once
// Subcommands of the `tissuetrack` executable. Each lives in its own cmd_<name>.cpp and registers
// itself on the root CLI11 app, storing the function to run when it was chosen.
#include <functional>

#include <CLI/CLI.hpp>

namespace tt::app {

// Exit codes shared by all subcommands.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;      // the job ran and failed (bad input, diverged, ...)
inline constexpr int kExitUsage = 2;        // bad command line or configuration
inline constexpr int kExitNotBuilt = 3;     // subcommand not part of this build yet

using Action = std::function<int()>;

// `action` is set by the subcommand's callback when it is selected on the command line.
void register_run(CLI::App& root, Action& action);
void register_prepare(CLI::App& root, Action& action);
void register_fem(CLI::App& root, Action& action);
void register_record(CLI::App& root, Action& action);
void register_pose(CLI::App& root, Action& action);
void register_track(CLI::App& root, Action& action);
void register_stereo_track(CLI::App& root, Action& action);
void register_labels(CLI::App& root, Action& action);
void register_console(CLI::App& root, Action& action);
void register_check_system(CLI::App& root, Action& action);

// For subcommands whose implementation is not part of this build: prints which issue-free
// description of what is missing and returns kExitNotBuilt.
int not_built(const char* name, const char* what);

}  // namespace tt::app
