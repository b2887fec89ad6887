#include "model_cache.hpp"

#include "internal.hpp"

#include <exception>

#include "tissuetrack/config/yaml_reader.hpp"
#include "tissuetrack/edge_node/node.hpp"
#include "tissuetrack/fem/material_library.hpp"
#include "tissuetrack/fem/model_file.hpp"
#include "tissuetrack/fem/prepare.hpp"

namespace tt::edge_node::detail {

fem::Model load_or_prepare_model(const NodeConfig& cfg, const std::string& tissue, std::FILE* log_file) {
  if (!cfg.model.empty()) {
    return fem::load_model(cfg.model);
  }
  // Prepared once per tissue and material, then cached: meshing takes seconds, loading milliseconds.
  const std::filesystem::path surface = cfg.config_dir / "phantoms" / (tissue + ".off");
  if (!std::filesystem::exists(surface)) {
    throw config::ConfigError(cfg.file.string() + ": key 'node.model': empty and there is no phantom " +
                              surface.string() + " to prepare for tissue '" + tissue + "'");
  }
  const std::filesystem::path cached = cache_dir() / "models" / (tissue + ".ttm");
  const fem::Material material = fem::load_material(tissue, cfg.config_dir);
  // A cached model is used while it is newer than everything it was made from, and of the material
  // (law and constants) the configuration names now.
  if (cache_is_current(cached, {surface, cfg.config_dir / "materials.yaml", cfg.config_dir / "prepare.yaml"})) {
    try {
      fem::Model model = fem::load_model(cached);
      if (model.material.same_constants(material)) {
        log_to(log_file, "model: %s (cached)\n", cached.string().c_str());
        return model;
      }
      log_to(log_file, "model: cached %s is of another material; preparing again\n", cached.string().c_str());
    } catch (const std::exception& e) {
      log_to(log_file, "model: cached %s unreadable (%s); preparing again\n", cached.string().c_str(), e.what());
    }
  }
  log_to(log_file, "model: preparing %s once into %s ...\n", surface.string().c_str(), cached.string().c_str());
  fem::PrepareOptions po = fem::load_prepare_options(cfg.config_dir);
  po.material = material;
  po.id = tissue;
  fem::Model model = fem::prepare_model(surface, po);
  std::filesystem::create_directories(cached.parent_path());
  const std::filesystem::path tmp = cached.string() + ".tmp";
  fem::save_model(tmp, model);
  std::filesystem::rename(tmp, cached);
  return model;
}

}  // namespace tt::edge_node::detail
