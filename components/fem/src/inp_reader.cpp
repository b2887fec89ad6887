#include "tissuetrack/fem/inp.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include "tissuetrack/fem/element.hpp"

namespace tt::fem {
namespace {

std::string upper(std::string_view s) {
  std::string out(s);
  for (auto& c : out) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return out;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

std::vector<std::string> split_fields(std::string_view line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (;;) {
    const auto comma = line.find(',', start);
    out.emplace_back(trim(line.substr(start, comma == std::string_view::npos ? comma : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  // A trailing comma continues nothing in our subset: drop the empty last field.
  if (out.size() > 1 && out.back().empty()) out.pop_back();
  return out;
}

struct Keyword {
  std::string name;                          // upper case, e.g. "SOLID SECTION"
  std::map<std::string, std::string> params; // upper-case keys; values as written (trimmed)
  int line = 0;
};

class Parser {
 public:
  Parser(std::string_view text, std::string file) : text_(text), file_(std::move(file)) {}

  Deck run();

 private:
  [[noreturn]] void fail(int line, const std::string& what) const {
    throw DeckError(file_ + ":" + std::to_string(line) + ": " + what);
  }

  std::int64_t to_int(const std::string& s, int line, const char* what) const {
    std::int64_t v = 0;
    const auto* end = s.data() + s.size();
    const auto r = std::from_chars(s.data(), end, v);
    if (s.empty() || r.ec != std::errc() || r.ptr != end) {
      fail(line, std::string("expected an integer ") + what + ", got '" + s + "'");
    }
    return v;
  }

  double to_double(const std::string& s, int line, const char* what) const {
    // Fortran-style exponents (1.5D3) appear in decks written by other tools.
    std::string t = s;
    for (auto& c : t) {
      if (c == 'd' || c == 'D') c = 'e';
    }
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(t.c_str(), &end);
    if (t.empty() || end != t.c_str() + t.size() || errno == ERANGE || !std::isfinite(v)) {
      fail(line, std::string("expected a number ") + what + ", got '" + s + "'");
    }
    return v;
  }

  Keyword parse_keyword(std::string_view line, int number) const {
    Keyword k;
    k.line = number;
    auto fields = split_fields(line.substr(1));
    k.name = upper(fields.front());
    // Collapse internal runs of spaces ("SOLID  SECTION").
    std::string collapsed;
    for (char c : k.name) {
      if (c == ' ' && !collapsed.empty() && collapsed.back() == ' ') continue;
      collapsed += c;
    }
    k.name = collapsed;
    for (std::size_t i = 1; i < fields.size(); ++i) {
      if (fields[i].empty()) continue;
      const auto eq = fields[i].find('=');
      if (eq == std::string::npos) {
        k.params[upper(trim(fields[i]))] = "";
      } else {
        k.params[upper(trim(std::string_view(fields[i]).substr(0, eq)))] =
            std::string(trim(std::string_view(fields[i]).substr(eq + 1)));
      }
    }
    return k;
  }

  const std::string& required(const Keyword& k, const char* param) const {
    const auto it = k.params.find(param);
    if (it == k.params.end() || it->second.empty()) {
      fail(k.line, "*" + k.name + " needs the parameter " + param + "=");
    }
    return it->second;
  }

  void check_params(const Keyword& k, std::initializer_list<const char*> allowed) const {
    for (const auto& [key, value] : k.params) {
      bool ok = false;
      for (const char* a : allowed) ok = ok || key == a;
      if (!ok) fail(k.line, "*" + k.name + ": unsupported parameter " + key);
    }
  }

  std::int32_t node_index(std::int64_t id, int line) const {
    const auto it = node_of_id_.find(id);
    if (it == node_of_id_.end()) fail(line, "node " + std::to_string(id) + " is not defined");
    return it->second;
  }

  // Resolves an *NSET / *BOUNDARY entry: a node id or the name of a defined set.
  void add_node_entry(const std::string& field, int line, std::vector<std::int32_t>& out) const {
    if (field.empty()) return;
    if (std::isdigit(static_cast<unsigned char>(field[0])) || field[0] == '-') {
      out.push_back(node_index(to_int(field, line, "node id"), line));
      return;
    }
    const auto it = nsets_.find(upper(field));
    if (it == nsets_.end()) fail(line, "node set '" + field + "' is not defined");
    out.insert(out.end(), it->second.begin(), it->second.end());
  }

  void add_element_entry(const std::string& field, int line, std::vector<std::int32_t>& out) const {
    if (field.empty()) return;
    if (std::isdigit(static_cast<unsigned char>(field[0])) || field[0] == '-') {
      const auto id = to_int(field, line, "element id");
      const auto it = element_of_id_.find(id);
      if (it == element_of_id_.end()) fail(line, "element " + std::to_string(id) + " is not defined");
      out.push_back(it->second);
      return;
    }
    const auto it = elsets_.find(upper(field));
    if (it == elsets_.end()) fail(line, "element set '" + field + "' is not defined");
    out.insert(out.end(), it->second.begin(), it->second.end());
  }

  void add_node_or_element(bool nodes, const std::string& field, int line,
                           std::vector<std::int32_t>& out) const {
    if (nodes) {
      add_node_entry(field, line, out);
    } else {
      add_element_entry(field, line, out);
    }
  }

  std::string_view text_;
  std::string file_;
  Deck deck_;
  std::map<std::int64_t, std::int32_t> node_of_id_;
  std::map<std::int64_t, std::int32_t> element_of_id_;
  std::map<std::string, std::vector<std::int32_t>> nsets_;
  std::map<std::string, std::vector<std::int32_t>> elsets_;
  struct MaterialDef {
    std::optional<std::pair<double, double>> elastic;  // E, nu (from *ELASTIC or *HYPERELASTIC)
    Law law = Law::kSvk;
    std::optional<double> density;
    int line = 0;
  };
  std::map<std::string, MaterialDef> materials_;
};

Deck Parser::run() {
  deck_.file = file_;
  // Split into lines, remembering numbers; drop comments and blank lines.
  std::vector<std::pair<int, std::string_view>> lines;
  {
    int number = 0;
    std::size_t pos = 0;
    while (pos <= text_.size()) {
      const auto nl = text_.find('\n', pos);
      std::string_view l = text_.substr(pos, nl == std::string_view::npos ? text_.size() - pos : nl - pos);
      ++number;
      l = trim(l);
      if (!l.empty() && !(l.size() >= 2 && l[0] == '*' && l[1] == '*')) lines.emplace_back(number, l);
      if (nl == std::string_view::npos) break;
      pos = nl + 1;
    }
  }
  if (lines.empty()) fail(1, "the deck is empty");

  static const std::set<std::string> kIgnored = {"NODE PRINT", "EL PRINT",       "NODE FILE",
                                                 "EL FILE",    "OUTPUT",         "NODE OUTPUT",
                                                 "ELEMENT OUTPUT", "CONTACT PRINT", "CONTACT FILE",
                                                 "HEADING"};
  std::string current_material;
  bool in_step = false;
  bool had_step = false;
  struct Section {
    std::string elset;
    std::string material;
    int line;
  };
  std::vector<Section> sections;
  struct BoundaryLine {
    std::string target;
    std::vector<std::int32_t> nodes;
    int first, last;
    double value;
    int line;
  };
  std::vector<BoundaryLine> boundaries;

  std::size_t i = 0;
  if (lines[0].second[0] != '*') fail(lines[0].first, "expected a keyword line starting with '*'");
  std::string last_block;  // keyword of the block the file ends in
  while (i < lines.size()) {
    const Keyword k = parse_keyword(lines[i].second, lines[i].first);
    last_block = k.name;
    ++i;
    const std::size_t data_begin = i;
    while (i < lines.size() && lines[i].second[0] != '*') ++i;
    const std::size_t data_end = i;
    auto data = [&](std::size_t j) { return split_fields(lines[j].second); };

    if (kIgnored.count(k.name)) continue;
    if (k.name == "NODE") {
      check_params(k, {"NSET"});
      std::vector<std::int32_t> members;
      for (std::size_t j = data_begin; j < data_end; ++j) {
        const int ln = lines[j].first;
        const auto f = data(j);
        if (f.size() < 4) fail(ln, "*NODE line needs: id, x, y, z");
        const auto id = to_int(f[0], ln, "node id");
        if (node_of_id_.count(id)) fail(ln, "node " + std::to_string(id) + " is defined twice");
        const auto index = static_cast<std::int32_t>(deck_.mesh.nodes_m.size());
        node_of_id_[id] = index;
        deck_.node_ids.push_back(id);
        deck_.mesh.nodes_m.emplace_back(to_double(f[1], ln, "x"), to_double(f[2], ln, "y"),
                                        to_double(f[3], ln, "z"));
        members.push_back(index);
      }
      if (k.params.count("NSET")) {
        auto& s = nsets_[upper(k.params.at("NSET"))];
        s.insert(s.end(), members.begin(), members.end());
      }
    } else if (k.name == "ELEMENT") {
      check_params(k, {"TYPE", "ELSET"});
      const std::string type = upper(required(k, "TYPE"));
      if (type != "C3D4") {
        fail(k.line, "element type " + type + " is not supported (only C3D4, the linear tetrahedron)");
      }
      std::vector<std::int32_t> members;
      for (std::size_t j = data_begin; j < data_end; ++j) {
        const int ln = lines[j].first;
        const auto f = data(j);
        if (f.size() != 5) fail(ln, "C3D4 element line needs: id, n1, n2, n3, n4");
        const auto id = to_int(f[0], ln, "element id");
        if (element_of_id_.count(id)) fail(ln, "element " + std::to_string(id) + " is defined twice");
        std::array<std::int32_t, 4> t{};
        for (int a = 0; a < 4; ++a) t[a] = node_index(to_int(f[a + 1], ln, "node id"), ln);
        const auto index = static_cast<std::int32_t>(deck_.mesh.tets.size());
        element_of_id_[id] = index;
        deck_.element_ids.push_back(id);
        deck_.element_lines.push_back(ln);
        deck_.mesh.tets.push_back(t);
        members.push_back(index);
      }
      if (k.params.count("ELSET")) {
        auto& s = elsets_[upper(k.params.at("ELSET"))];
        s.insert(s.end(), members.begin(), members.end());
      }
    } else if (k.name == "NSET" || k.name == "ELSET") {
      const bool nodes = k.name == "NSET";
      check_params(k, {nodes ? "NSET" : "ELSET", "GENERATE"});
      const std::string name = upper(required(k, nodes ? "NSET" : "ELSET"));
      std::vector<std::int32_t> members;
      for (std::size_t j = data_begin; j < data_end; ++j) {
        const int ln = lines[j].first;
        const auto f = data(j);
        if (k.params.count("GENERATE")) {
          if (f.size() < 2 || f.size() > 3) fail(ln, "GENERATE line needs: first, last[, increment]");
          const auto first = to_int(f[0], ln, "first id");
          const auto last = to_int(f[1], ln, "last id");
          const auto inc = f.size() == 3 ? to_int(f[2], ln, "increment") : 1;
          if (inc <= 0 || last < first) fail(ln, "GENERATE needs first <= last and increment > 0");
          for (auto id = first; id <= last; id += inc) {
            add_node_or_element(nodes, std::to_string(id), ln, members);
          }
        } else {
          for (const auto& field : f) add_node_or_element(nodes, field, ln, members);
        }
      }
      auto& s = (nodes ? nsets_ : elsets_)[name];
      s.insert(s.end(), members.begin(), members.end());
    } else if (k.name == "MATERIAL") {
      check_params(k, {"NAME"});
      current_material = upper(required(k, "NAME"));
      if (materials_.count(current_material)) fail(k.line, "material " + current_material + " is defined twice");
      materials_[current_material].line = k.line;
    } else if (k.name == "HYPERELASTIC") {
      if (current_material.empty()) fail(k.line, "*HYPERELASTIC outside a *MATERIAL");
      auto& m = materials_[current_material];
      check_params(k, {"NEO HOOKE"});
      if (!k.params.count("NEO HOOKE")) {
        fail(k.line, "*HYPERELASTIC is supported with NEO HOOKE only (*HYPERELASTIC, NEO HOOKE)");
      }
      if (m.elastic) fail(k.line, "material " + current_material + " has both *ELASTIC and *HYPERELASTIC");
      if (data_end - data_begin != 1) fail(k.line, "*HYPERELASTIC, NEO HOOKE needs one data line: C10, D1");
      const auto f = data(data_begin);
      const int ln = lines[data_begin].first;
      if (f.size() < 2) fail(ln, "*HYPERELASTIC, NEO HOOKE line needs: C10, D1");
      if (f.size() > 2 && !f[2].empty()) fail(ln, "temperature-dependent *HYPERELASTIC is not supported");
      const double c10 = to_double(f[0], ln, "C10");
      const double d1 = to_double(f[1], ln, "D1");
      if (!(c10 > 0.0)) fail(ln, "NEO HOOKE needs C10 > 0 (C10 = mu / 2), got " + f[0]);
      if (!(d1 > 0.0)) {
        fail(ln, "NEO HOOKE needs D1 > 0 (D1 = 2 / K; D1 = 0 is incompressible, which explicit dynamics "
                 "cannot model), got " + f[1]);
      }
      // Back to E and nu (decision 0205): mu = 2 C10, K = 2 / D1.
      const double mu = 2.0 * c10, bulk = 2.0 / d1;
      m.elastic = {9.0 * bulk * mu / (3.0 * bulk + mu), (3.0 * bulk - 2.0 * mu) / (2.0 * (3.0 * bulk + mu))};
      m.law = Law::kNeoHookean;
    } else if (k.name == "ELASTIC" || k.name == "DENSITY") {
      if (current_material.empty()) fail(k.line, "*" + k.name + " outside a *MATERIAL");
      auto& m = materials_[current_material];
      if (k.name == "ELASTIC") {
        check_params(k, {"TYPE"});
        if (k.params.count("TYPE") && upper(k.params.at("TYPE")) != "ISO" &&
            upper(k.params.at("TYPE")) != "ISOTROPIC") {
          fail(k.line, "*ELASTIC TYPE=" + k.params.at("TYPE") + " is not supported (only isotropic)");
        }
        if (m.elastic) fail(k.line, "material " + current_material + " has both *ELASTIC and *HYPERELASTIC");
        if (data_end - data_begin != 1) fail(k.line, "*ELASTIC needs one data line: E, nu");
        const auto f = data(data_begin);
        const int ln = lines[data_begin].first;
        if (f.size() < 2) fail(ln, "*ELASTIC line needs: E, nu");
        if (f.size() > 2 && !f[2].empty()) fail(ln, "temperature-dependent *ELASTIC is not supported");
        m.elastic = {to_double(f[0], ln, "Young's modulus"), to_double(f[1], ln, "Poisson's ratio")};
      } else {
        check_params(k, {});
        if (data_end - data_begin != 1) fail(k.line, "*DENSITY needs one data line: rho");
        const auto f = data(data_begin);
        m.density = to_double(f[0], lines[data_begin].first, "density");
      }
    } else if (k.name == "SOLID SECTION") {
      check_params(k, {"ELSET", "MATERIAL"});
      sections.push_back({upper(required(k, "ELSET")), upper(required(k, "MATERIAL")), k.line});
    } else if (k.name == "STEP") {
      check_params(k, {"NLGEOM", "INC", "NAME"});
      if (in_step) fail(k.line, "*STEP inside a step (missing *END STEP)");
      if (had_step) fail(k.line, "only one *STEP is supported");
      in_step = had_step = true;
      deck_.has_step = true;
      if (k.params.count("NLGEOM")) {
        const auto v = upper(k.params.at("NLGEOM"));
        deck_.nlgeom = v.empty() || v == "YES";
      }
    } else if (k.name == "STATIC") {
      if (!in_step) fail(k.line, "*STATIC outside a *STEP");
    } else if (k.name == "END STEP") {
      if (!in_step) fail(k.line, "*END STEP without *STEP");
      in_step = false;
    } else if (k.name == "BOUNDARY") {
      check_params(k, {"OP"});
      if (k.params.count("OP") && upper(k.params.at("OP")) != "MOD" && upper(k.params.at("OP")) != "NEW") {
        fail(k.line, "*BOUNDARY OP=" + k.params.at("OP") + " is not supported");
      }
      for (std::size_t j = data_begin; j < data_end; ++j) {
        const int ln = lines[j].first;
        const auto f = data(j);
        if (f.size() < 2 || f.size() > 4) fail(ln, "*BOUNDARY line needs: node or set, first dof[, last dof[, value]]");
        BoundaryLine b;
        b.line = ln;
        b.target = f[0];
        add_node_entry(f[0], ln, b.nodes);
        b.first = static_cast<int>(to_int(f[1], ln, "first dof"));
        b.last = f.size() >= 3 && !f[2].empty() ? static_cast<int>(to_int(f[2], ln, "last dof")) : b.first;
        b.value = f.size() == 4 ? to_double(f[3], ln, "prescribed value") : 0.0;
        if (b.first < 1 || b.last > 3 || b.last < b.first) {
          fail(ln, "dof range " + std::to_string(b.first) + ".." + std::to_string(b.last) +
                       " is not within 1..3 (C3D4 nodes have displacements only)");
        }
        boundaries.push_back(std::move(b));
      }
    } else {
      fail(k.line, "keyword *" + k.name + " is not supported");
    }
  }
  if (in_step) fail(lines.back().first, "missing *END STEP");
  if (deck_.mesh.nodes_m.empty()) fail(lines.back().first, "the deck defines no nodes (*NODE)");
  if (deck_.mesh.tets.empty()) fail(lines.back().first, "the deck defines no C3D4 elements (*ELEMENT)");

  // Material: every element needs a section, all sections one material.
  if (sections.empty()) {
    // A file that ends in its mesh data was most likely cut off there.
    const std::string cut = last_block == "ELEMENT" || last_block == "NODE"
                                ? "the deck ends inside its *" + last_block + " data (cut off?): "
                                : "";
    fail(lines.back().first, cut + "no *SOLID SECTION assigns a material to the elements");
  }
  std::vector<int> covered(deck_.mesh.tets.size(), 0);
  std::string material_name;
  for (const auto& s : sections) {
    const auto set = elsets_.find(s.elset);
    if (set == elsets_.end()) fail(s.line, "element set '" + s.elset + "' is not defined");
    const auto mat = materials_.find(s.material);
    if (mat == materials_.end()) fail(s.line, "material '" + s.material + "' is not defined");
    if (!mat->second.elastic) {
      fail(mat->second.line, "material '" + s.material + "' has no *ELASTIC or *HYPERELASTIC, NEO HOOKE");
    }
    if (!material_name.empty() && material_name != s.material) {
      fail(s.line, "sections use materials " + material_name + " and " + s.material +
                       "; one material per model is supported");
    }
    material_name = s.material;
    for (auto e : set->second) covered[e] = 1;
  }
  for (std::size_t e = 0; e < covered.size(); ++e) {
    if (!covered[e]) {
      fail(deck_.element_lines[e], "element " + std::to_string(deck_.element_ids[e]) +
                                       " has no *SOLID SECTION (missing material)");
    }
  }
  const auto& md = materials_.at(material_name);
  deck_.material.name = material_name;
  deck_.material.youngs_modulus_pa = md.elastic->first;
  deck_.material.poisson_ratio = md.elastic->second;
  deck_.material.law = md.law;
  deck_.has_density = md.density.has_value();
  deck_.material.density_kg_m3 = md.density.value_or(1000.0);
  try {
    deck_.material.validate();
  } catch (const ModelError& e) {
    fail(md.line, e.what());
  }

  // Constraints grouped by target; one owner per node component.
  std::map<std::pair<std::int32_t, int>, int> owner_line;
  std::map<std::string, std::size_t> group_of;
  for (const auto& b : boundaries) {
    const bool is_id = std::isdigit(static_cast<unsigned char>(b.target[0])) || b.target[0] == '-';
    const std::string name = is_id ? "node " + b.target : upper(b.target);
    auto [it, fresh] = group_of.try_emplace(name, deck_.constraints.size());
    if (fresh) {
      deck_.constraints.push_back(DeckConstraint{});
      deck_.constraints.back().name = name;
      deck_.constraints.back().line = b.line;
    }
    auto& g = deck_.constraints[it->second];
    for (const auto n : b.nodes) {
      auto pos = std::find(g.nodes.begin(), g.nodes.end(), n);
      std::size_t idx = static_cast<std::size_t>(pos - g.nodes.begin());
      if (pos == g.nodes.end()) {
        g.nodes.push_back(n);
        g.axes.push_back(0);
        g.values_m.push_back(Eigen::Vector3d::Zero());
        idx = g.nodes.size() - 1;
      }
      for (int d = b.first; d <= b.last; ++d) {
        const auto key = std::make_pair(n, d);
        const auto prev = owner_line.find(key);
        if (prev != owner_line.end() && !(g.axes[idx] & (1u << (d - 1)))) {
          fail(b.line, "node " + std::to_string(deck_.node_ids[n]) + " dof " + std::to_string(d) +
                           " is already prescribed on line " + std::to_string(prev->second));
        }
        owner_line[key] = b.line;
        g.axes[idx] |= static_cast<std::uint8_t>(1u << (d - 1));
        g.values_m[idx][d - 1] = b.value;
        if (b.value != 0.0) g.prescribes_motion = true;
      }
    }
  }
  for (const auto& [name, nodes] : nsets_) deck_.node_sets.push_back(NodeSet{name, nodes});
  return std::move(deck_);
}

}  // namespace

Deck parse_inp(std::string_view text, const std::string& file_name) {
  return Parser(text, file_name).run();
}

Deck read_inp(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw DeckError(file.string() + ": cannot open the deck");
  std::ostringstream os;
  os << in.rdbuf();
  return parse_inp(os.str(), file.string());
}

Model build_deck_model(const Deck& deck, const BuildOptions& options) {
  const auto& x = deck.mesh.nodes_m;
  for (std::size_t e = 0; e < deck.mesh.tets.size(); ++e) {
    const auto& t = deck.mesh.tets[e];
    const std::string where = deck.file + ":" + std::to_string(deck.element_lines[e]) + ": element " +
                              std::to_string(deck.element_ids[e]);
    for (int a = 0; a < 4; ++a) {
      for (int b = 0; b < a; ++b) {
        if (t[a] == t[b]) throw DeckError(where + " uses node " + std::to_string(deck.node_ids[t[a]]) + " twice");
      }
    }
    const double q = tet_quality(x[t[0]], x[t[1]], x[t[2]], x[t[3]]);
    if (std::fabs(q) < options.min_quality) {
      std::ostringstream os;
      os << where << " is degenerate: quality " << q << " (6*sqrt(2)*V/l_rms^3), need at least "
         << options.min_quality;
      throw DeckError(os.str());
    }
    if (q < 0.0) {
      std::ostringstream os;
      os << where << " is inverted: negative volume "
         << tet_signed_volume(x[t[0]], x[t[1]], x[t[2]], x[t[3]])
         << " m3 in the given node order (C3D4 needs n4 on the side where (n2-n1)x(n3-n1) points)";
      throw DeckError(os.str());
    }
  }
  Model m = build_model(std::filesystem::path(deck.file).stem().string(), deck.mesh, deck.material, options);
  m.node_sets = deck.node_sets;
  return m;
}

}  // namespace tt::fem
