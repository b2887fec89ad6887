#pragma once
// The node's tissue model: the configured .ttm, else the tissue's phantom prepared once and cached
// (meshing takes seconds, loading milliseconds). A cached model is used while it is newer than
// everything it was made from and of the material the configuration names now.
#include <cstdio>
#include <string>

#include "tissuetrack/edge_node/node_config.hpp"
#include "tissuetrack/fem/model.hpp"

namespace tt::edge_node::detail {

// Throws tt::config::ConfigError when there is neither a model nor a phantom to prepare; notes
// what it did on `log` (nullptr: silent).
fem::Model load_or_prepare_model(const NodeConfig& config, const std::string& tissue, std::FILE* log);

}  // namespace tt::edge_node::detail
