#pragma once
// Reader for the Abaqus/CalculiX input-deck subset that describes a static problem on a C3D4 mesh:
// *NODE, *ELEMENT (TYPE=C3D4), *NSET and *ELSET (lists, nested set names, GENERATE), *MATERIAL,
// *ELASTIC (isotropic; Saint-Venant-Kirchhoff under NLGEOM), *HYPERELASTIC, NEO HOOKE (C10, D1; the
// neo-Hookean law, mapped to E and nu by mu = 2 C10, K = 2 / D1), *DENSITY, *SOLID SECTION, *BOUNDARY (fixed and prescribed values, node ids
// or set names, dof ranges 1..3), *STEP / *STATIC / *END STEP. Output requests (*NODE PRINT,
// *EL PRINT, *NODE FILE, *EL FILE, *OUTPUT, *NODE OUTPUT, *ELEMENT OUTPUT) and ** comments are
// ignored; any other keyword is an error naming its line. Not real-time safe.
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "tissuetrack/fem/model.hpp"

namespace tt::fem {

// Thrown for every problem in a deck; what() is "<file>:<line>: <what>".
class DeckError : public ModelError {
 public:
  using ModelError::ModelError;
};

// One group of prescribed components: all *BOUNDARY lines naming the same set or node.
struct DeckConstraint {
  std::string name;                // set name as written (upper case), or "node <id>"
  std::vector<std::int32_t> nodes; // dense node indices
  std::vector<std::uint8_t> axes;  // per entry of `nodes`: mask of prescribed components
  std::vector<Eigen::Vector3d> values_m;  // per entry: prescribed displacement (0 where fixed)
  bool prescribes_motion = false;  // some value is nonzero
  int line = 0;                    // first *BOUNDARY data line of the group
};

struct Deck {
  std::string file;
  std::vector<std::int64_t> node_ids;     // dense index -> id in the deck
  std::vector<std::int64_t> element_ids;  // dense index -> id in the deck
  std::vector<int> element_lines;         // dense index -> line of its definition
  TetMesh mesh;                           // as written (orientation unchanged)
  Material material;
  bool has_density = false;               // *DENSITY given (a static solution does not need it)
  bool has_step = false;                  // a *STEP was given (a deck cut off before it has none)
  bool nlgeom = false;                    // *STEP, NLGEOM given
  std::vector<NodeSet> node_sets;         // every *NSET, names upper case
  std::vector<DeckConstraint> constraints;
};

Deck parse_inp(std::string_view text, const std::string& file_name);
Deck read_inp(const std::filesystem::path& file);

// Checks every element (inverted: negative volume in the deck's node order; degenerate: quality
// below `options.min_quality`), naming the deck's element id and line, then builds the model.
Model build_deck_model(const Deck& deck, const BuildOptions& options);

}  // namespace tt::fem
