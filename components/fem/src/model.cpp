#include "tissuetrack/fem/model.hpp"

namespace tt::fem {

const NodeSet* Model::find_set(const std::string& name) const {
  for (const auto& s : node_sets) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

}  // namespace tt::fem
