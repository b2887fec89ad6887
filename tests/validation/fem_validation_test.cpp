// Validation of `tissuetrack fem solve` against CalculiX (ccx, static, NLGEOM: *ELASTIC is then
// Saint-Venant-Kirchhoff, *HYPERELASTIC, NEO HOOKE the compressible neo-Hooke law, as in our
// stepper) on generated decks, and of the stepper against analytic solutions.
#include <algorithm>
#include <array>
#include <iomanip>
#include <sys/wait.h>
#include <unistd.h>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tissuetrack/json/json_file.hpp"
#include "tissuetrack/fem/stepper.hpp"
#include "tissuetrack/fem/structured_mesh.hpp"
#include "ccx_dat.hpp"
#include "../../components/fem/tests/homogeneous_cube.hpp"
#include "../../components/fem/tests/scratch_dir.hpp"

namespace fs = std::filesystem;
namespace tt::fem {
namespace {

const Material kKidney{"KIDNEY", 1000.0, 1500.0, 0.45};
const Material kSponge{"SPONGE", 14.3, 76261.0, 0.30};

fs::path work_dir(const std::string& name) {
  const fs::path d = testing::scratch_dir("tt_fem_validation_") / name;
  fs::create_directories(d);
  return d;
}

struct Problem {
  TetMesh mesh;
  Material material;
  std::vector<std::int32_t> fixed;  // all dofs held
  std::vector<std::int32_t> tool;   // prescribed displacement
  Eigen::Vector3d tool_u = Eigen::Vector3d::Zero();
  std::uint8_t tool_axes = kAllAxes;
};

std::string nset(const std::string& name, const std::vector<std::int32_t>& nodes) {
  std::ostringstream os;
  os << "*NSET, NSET=" << name << "\n";
  for (std::size_t i = 0; i < nodes.size(); ++i) os << nodes[i] + 1 << ((i % 10 == 9 || i + 1 == nodes.size()) ? "\n" : ", ");
  return os.str();
}

// Deck ids are 1-based dense indices; element orientation made positive here as ccx needs.
std::string make_deck(const Problem& p, bool for_ccx) {
  std::ostringstream os;
  os << std::setprecision(12);
  os << "** generated validation deck\n*NODE, NSET=NALL\n";
  for (std::size_t i = 0; i < p.mesh.nodes_m.size(); ++i) {
    const auto& x = p.mesh.nodes_m[i];
    os << i + 1 << ", " << x.x() << ", " << x.y() << ", " << x.z() << "\n";
  }
  os << "*ELEMENT, TYPE=C3D4, ELSET=EALL\n";
  for (std::size_t e = 0; e < p.mesh.tets.size(); ++e) {
    auto t = p.mesh.tets[e];
    const auto& X = p.mesh.nodes_m;
    if ((X[t[1]] - X[t[0]]).dot((X[t[2]] - X[t[0]]).cross(X[t[3]] - X[t[0]])) < 0) std::swap(t[2], t[3]);
    os << e + 1 << ", " << t[0] + 1 << ", " << t[1] + 1 << ", " << t[2] + 1 << ", " << t[3] + 1 << "\n";
  }
  os << nset("FIXED", p.fixed) << nset("TOOL", p.tool);
  os << "*MATERIAL, NAME=" << p.material.name << "\n";
  if (p.material.law == Law::kNeoHookean) {
    os << "*HYPERELASTIC, NEO HOOKE\n" << p.material.neo_hooke_c10_pa() << ", " << p.material.neo_hooke_d1_per_pa() << "\n";
  } else {
    os << "*ELASTIC\n" << p.material.youngs_modulus_pa << ", " << p.material.poisson_ratio << "\n";
  }
  os << "*DENSITY\n" << p.material.density_kg_m3 << "\n";
  os << "*SOLID SECTION, ELSET=EALL, MATERIAL=" << p.material.name << "\n";
  os << "*STEP, NLGEOM, INC=1000\n*STATIC\n0.05, 1.0, 1e-6, 0.1\n*BOUNDARY\nFIXED, 1, 3\n";
  for (int a = 0; a < 3; ++a) {
    if (p.tool_axes & (1u << a)) os << "TOOL, " << a + 1 << ", " << a + 1 << ", " << p.tool_u[a] << "\n";
  }
  if (for_ccx) {
    os << "*NODE PRINT, NSET=NALL\nU\n*NODE PRINT, NSET=TOOL, TOTALS=ONLY\nRF\n";
  }
  os << "*END STEP\n";
  return os.str();
}

int run(const std::string& cmd) {
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

struct Solution {
  std::map<long, Eigen::Vector3d> u;
  Eigen::Vector3d tool_force = Eigen::Vector3d::Zero();
  tt::json::Json report;  // our JSON report
};

double json_number(const tt::json::Json& js, const std::string& key) {
  return js.contains(key) && js[key].is_number() ? js[key].get<double>() : NAN;
}

Solution read_ccx(const fs::path& dat) {
  const validation::CcxResult c = validation::read_ccx_dat(dat);
  Solution s;
  s.u = c.u;
  s.tool_force = c.tool_force;
  return s;
}

Solution read_ours(const fs::path& csv, const fs::path& report) {
  Solution s;
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "node,ux,uy,uz");
  while (std::getline(in, line)) {
    for (auto& c : line) if (c == ',') c = ' ';
    std::istringstream ls(line);
    long id;
    double x, y, z;
    if (ls >> id >> x >> y >> z) s.u[id] = {x, y, z};
  }
  s.report = tt::json::read_file(report);
  EXPECT_EQ(s.report["converged"], true) << s.report.dump(2);
  bool tool_found = false;
  for (const auto& r : s.report["reactions"]) {
    if (r["set"] != "TOOL") continue;
    tool_found = true;
    for (int k = 0; k < 3; ++k) s.tool_force[k] = r["force_n"][k].get<double>();
  }
  EXPECT_TRUE(tool_found) << s.report.dump(2);
  return s;
}

void compare_with_ccx(const std::string& name, const Problem& p, double tolerance) {
  if (run("command -v ccx > /dev/null 2>&1") != 0) GTEST_SKIP() << "ccx (calculix-ccx) is not installed";
  const fs::path dir = work_dir(name);
  { std::ofstream(dir / "ccx_job.inp") << make_deck(p, true); }
  { std::ofstream(dir / "ours.inp") << make_deck(p, false); }
  ASSERT_EQ(0, run("cd '" + dir.string() + "' && ccx -i ccx_job > ccx.log 2>&1")) << "ccx failed, see " << dir;
  std::ostringstream cmd;
  cmd << TT_EXE << " fem solve '" << (dir / "ours.inp").string() << "' --displacements '"
      << (dir / "ours.csv").string() << "' --report '" << (dir / "ours.json").string()
      << "' --max-steps 300000 --tolerance " << tolerance << " > '" << (dir / "ours.log").string() << "' 2>&1";
  ASSERT_EQ(0, run(cmd.str())) << "fem solve failed, see " << dir;
  const Solution ref = read_ccx(dir / "ccx_job.dat");
  const Solution ours = read_ours(dir / "ours.csv", dir / "ours.json");
  ASSERT_EQ(ref.u.size(), p.mesh.nodes_m.size());
  ASSERT_EQ(ours.u.size(), p.mesh.nodes_m.size());
  double umax = 0.0, err = 0.0;
  for (const auto& [id, u] : ref.u) {
    umax = std::max(umax, u.norm());
    err = std::max(err, (ours.u.at(id) - u).norm());
  }
  const double force_err = (ours.tool_force - ref.tool_force).norm() / ref.tool_force.norm();
  std::printf("[ figures  ] %s: %zu elements, max |u| %.4g mm, max nodal error %.4f%% of it, tool force "
              "ccx %.6g N ours %.6g N (error %.4f%%); %.0f steps, %.3f s, quasi-static relaxation at rate %.5f "
              "per step (slowest mode %.4g rad/s with the fictitious masses), error bound %.3g m\n",
              name.c_str(), p.mesh.tets.size(), umax * 1e3, 100.0 * err / umax, ref.tool_force.norm(),
              ours.tool_force.norm(), 100.0 * force_err, json_number(ours.report, "steps"),
              json_number(ours.report, "wall_time_s"), json_number(ours.report, "convergence_rate"),
              json_number(ours.report, "slowest_mode_rad_s"), json_number(ours.report, "error_bound_m"));
  EXPECT_EQ(ours.report["relaxation"], "quasi_static") << ours.report.dump(2);
  // Pass criteria: max nodal error <= 0.5% of the largest displacement, reaction force within 1%.
  EXPECT_GT(umax, 0.0);
  EXPECT_LE(err, 0.005 * umax);
  EXPECT_LE(force_err, 0.01);
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);  // keep the files of a failure to look at
}

std::vector<std::int32_t> select(const TetMesh& m, auto pred) {
  std::vector<std::int32_t> out;
  for (std::size_t i = 0; i < m.nodes_m.size(); ++i) {
    if (pred(m.nodes_m[i])) out.push_back(static_cast<std::int32_t>(i));
  }
  return out;
}

Material with_law(Material m, Law law) {
  m.law = law;
  return m;
}

Problem indented_block(Law law) {
  Problem p;
  p.mesh = box_mesh({0.03, 0.03, 0.02}, 6, 6, 4);
  p.material = with_law(kKidney, law);
  p.fixed = select(p.mesh, [](const Eigen::Vector3d& x) { return x.z() < 1e-9; });
  p.tool = select(p.mesh, [](const Eigen::Vector3d& x) {
    return x.z() > 0.02 - 1e-9 && std::fabs(x.x() - 0.015) < 0.006 && std::fabs(x.y() - 0.015) < 0.006;
  });
  p.tool_u = {0, 0, -0.003};
  p.tool_axes = kAxisZ;
  return p;
}

// A slender bar: its bending mode is far below a shear-wave estimate, so this checks that the damping
// follows the slowest mode (decision 0201) as well as large-rotation accuracy.
Problem cantilever(Law law) {
  Problem p;
  p.mesh = box_mesh({0.06, 0.01, 0.01}, 12, 2, 2);
  p.material = with_law(kSponge, law);
  p.fixed = select(p.mesh, [](const Eigen::Vector3d& x) { return x.x() < 1e-9; });
  p.tool = select(p.mesh, [](const Eigen::Vector3d& x) { return x.x() > 0.06 - 1e-9; });
  p.tool_u = {0, 0, 0.012};  // 20% of the length: clearly geometrically nonlinear
  p.tool_axes = kAxisZ;
  return p;
}

// An organ-like ellipsoid on its flattened base, indented at the top.
Problem organ(Law law) {
  Problem p;
  p.mesh = ellipsoid_mesh({0.04, 0.025, 0.018}, 10);
  p.material = with_law(kKidney, law);
  double z0 = 1e9, z1 = -1e9;
  for (const auto& x : p.mesh.nodes_m) {
    z0 = std::min(z0, x.z());
    z1 = std::max(z1, x.z());
  }
  p.fixed = select(p.mesh, [z0](const Eigen::Vector3d& x) { return x.z() < z0 + 1e-9; });
  p.tool = select(p.mesh, [z1](const Eigen::Vector3d& x) { return x.z() > z1 - 1e-9 && std::hypot(x.x(), x.y()) < 0.006; });
  p.tool_u = {0, 0, -0.004};
  p.tool_axes = kAxisZ;
  return p;
}

// A 20 mm kidney block bonded to the floor, its top pressed down 35% by a frictionless plate
// (z prescribed, x and y free): barrelling, J down to about 0.75 and strong shear at the bonded rim.
Problem deep_compression(Law law) {
  Problem p;
  p.mesh = box_mesh({0.02, 0.02, 0.02}, 5, 5, 5);
  p.material = with_law(kKidney, law);
  p.fixed = select(p.mesh, [](const Eigen::Vector3d& x) { return x.z() < 1e-9; });
  p.tool = select(p.mesh, [](const Eigen::Vector3d& x) { return x.z() > 0.02 - 1e-9; });
  p.tool_u = {0, 0, -0.007};
  p.tool_axes = kAxisZ;
  return p;
}

TEST(CalculiX, IndentedBlock) { compare_with_ccx("indented_block", indented_block(Law::kSvk), 1e-6); }

TEST(CalculiX, CantileverLargeTipDisplacement) {
  // Settle tolerance 5e-5: in float32 the tip displacement (12 mm) is quantised to ~1e-9 m, which
  // moves the out-of-balance force of this stiff bar by ~1.5e-5 of the tip force: the floor of the
  // residual. The accuracy criteria below are the full ones.
  compare_with_ccx("cantilever", cantilever(Law::kSvk), 5e-5);
}

TEST(CalculiX, IndentedOrganShape) {
  const Problem p = organ(Law::kSvk);
  ASSERT_FALSE(p.tool.empty());
  compare_with_ccx("organ", p, 1e-5);
}

// The same problems with *HYPERELASTIC, NEO HOOKE (C10 = mu / 2, D1 = 2 / K of the same E and nu).
TEST(CalculiXNeoHooke, IndentedBlock) { compare_with_ccx("nh_indented_block", indented_block(Law::kNeoHookean), 1e-6); }

TEST(CalculiXNeoHooke, CantileverLargeTipDisplacement) {
  compare_with_ccx("nh_cantilever", cantilever(Law::kNeoHookean), 5e-5);
}

TEST(CalculiXNeoHooke, IndentedOrganShape) { compare_with_ccx("nh_organ", organ(Law::kNeoHookean), 1e-5); }

TEST(CalculiXNeoHooke, DeepCompression) {
  // Settle tolerance 2e-5: the residual of this stiffened block stalls at ~6e-6 in float32 (as the
  // cantilever's does); the accuracy criteria are the full ones.
  compare_with_ccx("nh_deep_compression", deep_compression(Law::kNeoHookean), 2e-5);
}

// The same 35% compression with *ELASTIC (Saint-Venant-Kirchhoff): its stress in compression has a
// maximum (at a stretch of 1/sqrt(3) in uniaxial strain), so the bonded block's rim collapses. CalculiX
// stops at about 74% of the load (increment size below the minimum) and fem solve reports the
// inverted element instead of a result; neo-Hooke holds the full load (above).
TEST(CalculiX, DeepCompressionIsBeyondSaintVenantKirchhoff) {
  const Problem p = deep_compression(Law::kSvk);
  const fs::path dir = work_dir("svk_deep_compression");
  { std::ofstream(dir / "ours.inp") << make_deck(p, false); }
  std::ostringstream cmd;
  cmd << TT_EXE << " fem solve '" << (dir / "ours.inp").string() << "' --report '" << (dir / "ours.json").string()
      << "' --max-steps 300000 --tolerance 2e-5 > '" << (dir / "ours.log").string() << "' 2>&1";
  EXPECT_NE(0, run(cmd.str()));
  const tt::json::Json js = tt::json::read_file(dir / "ours.json");
  EXPECT_EQ(js["converged"], false) << js.dump(2);
  const std::string failure = js.value("failure", std::string("none"));
  EXPECT_NE(failure.find("inverted"), std::string::npos) << js.dump(2);
  std::string ccx = "not run (ccx is not installed)";
  if (run("command -v ccx > /dev/null 2>&1") == 0) {
    { std::ofstream(dir / "ccx_job.inp") << make_deck(p, true); }
    ccx = run("cd '" + dir.string() + "' && ccx -i ccx_job > ccx.log 2>&1") == 0 ? "finished" : "failed";
    std::ifstream sta(dir / "ccx_job.sta");
    std::string line, last;
    while (std::getline(sta, line)) {
      if (line.find_first_not_of(" \t\r") != std::string::npos) last = line;
    }
    ccx += ", last increment (step inc att iter dt time): " + last;
  }
  std::printf("[ figures  ] svk deep compression: fem solve %s; CalculiX %s\n", failure.c_str(), ccx.c_str());
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);
}

// Settles `s` to the residual tolerance (after the ramp).
void settle(Stepper& s, double tolerance, int ramp) {
  while (s.stats().step < 2'000'000 && (s.stats().step <= ramp || s.stats().residual > tolerance)) {
    ASSERT_TRUE(s.step_n(50)) << s.describe_invalid();
  }
}

TEST(Analytic, UniaxialStretchOf30Percent) {
  // nu = 0: lambda = 0, so with symmetry supports the lateral faces stay stress-free and the state is
  // homogeneous: P11 = E a (a^2 - 1) / 2 exactly.
  const double L = 0.01, a = 1.3, E = 5000.0;
  const Model m = build_model("cube", box_mesh({L, L, L}, 3, 3, 3), Material{"nu0", 1000.0, E, 0.0}, {});
  Stepper s;
  test::relax_uniaxial_cube(s, m, L, 0, a * L);
  if (HasFatalFailure()) return;
  const double expected = E * a * (a * a - 1.0) / 2.0 * L * L;  // P11 times the reference area
  const double got = s.reaction_n(1).x();
  std::printf("[ figures  ] uniaxial 30%%: force %.6g N, analytic %.6g N, error %.4f%%\n", got, expected,
              100.0 * std::fabs(got / expected - 1.0));
  EXPECT_NEAR(got, expected, 1e-3 * expected);
}

TEST(Analytic, PatchTestReproducesHomogeneousDeformation) {
  // Affine displacement on the boundary: the interior must follow it exactly (constant stress).
  const double L = 0.02;
  const Model m = build_model("patch", box_mesh({L, L, L}, 4, 4, 4), kKidney, {});
  Eigen::Matrix3d G;
  G << 0.05, 0.02, -0.01, 0.0, -0.03, 0.015, 0.01, 0.0, 0.04;
  std::vector<NodeTarget> boundary;
  std::vector<std::int32_t> interior;
  for (std::size_t i = 0; i < m.mesh.nodes_m.size(); ++i) {
    const auto& x = m.mesh.nodes_m[i];
    const bool on = (x.array() < 1e-12).any() || (x.array() > L - 1e-12).any();
    if (on) boundary.push_back({static_cast<std::int32_t>(i), (x + G * x).cast<float>(), kAllAxes});
    else interior.push_back(static_cast<std::int32_t>(i));
  }
  StepperConfig cfg;
  cfg.ramp_steps = 200;
  cfg.sets = {{"boundary", boundary.size()}};
  Stepper s;
  s.configure(m, cfg);
  ASSERT_EQ(s.set_targets(0, boundary), TargetStatus::kOk);
  settle(s, 1e-6, cfg.ramp_steps);
  double err = 0.0, umax = 0.0;
  for (auto n : interior) {
    const Eigen::Vector3d expected = G * m.mesh.nodes_m[n];
    umax = std::max(umax, expected.norm());
    err = std::max(err, (s.displacements_m()[n].cast<double>() - expected).norm());
  }
  std::printf("[ figures  ] patch test: max interior error %.3g of %.3g m\n", err, umax);
  EXPECT_LT(err, 1e-4 * umax);
  // Uniform stress: every element has the same von Mises stress.
  const auto vm = s.von_mises_pa();
  const auto [lo, hi] = std::minmax_element(vm.begin(), vm.end());
  EXPECT_LT(*hi - *lo, 1e-3 * *hi);
}

TEST(Analytic, TwiceTheStableStepIsReportedNotPublished) {
  const Model m = build_model("box", box_mesh({0.02, 0.02, 0.02}, 4, 4, 4), kKidney, {});
  StepperConfig cfg;
  cfg.time_step_s = 2.0 * m.critical_time_step_s;
  cfg.sets = {{"bottom", m.mesh.nodes_m.size()}};
  Stepper s;
  s.configure(m, cfg);
  std::vector<NodeTarget> t;
  for (std::size_t i = 0; i < m.mesh.nodes_m.size(); ++i) {
    if (m.mesh.nodes_m[i].z() < 1e-12) t.push_back({static_cast<std::int32_t>(i), (m.mesh.nodes_m[i] + Eigen::Vector3d(0, 0, 0.001)).cast<float>(), kAllAxes});
  }
  ASSERT_EQ(s.set_targets(0, t), TargetStatus::kOk);
  bool valid = true;
  for (int i = 0; i < 500 && valid; ++i) valid = s.step_n(10);
  std::printf("[ figures  ] 2x critical step: %s\n", s.describe_invalid().c_str());
  EXPECT_FALSE(valid);
  EXPECT_TRUE(s.positions_m().empty());
}

}  // namespace
}  // namespace tt::fem
