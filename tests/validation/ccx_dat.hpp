#pragma once
// Reads what a CalculiX job printed to its .dat file for the validation tests and fem_ccx_bench:
// the displacements of node set NALL (*NODE PRINT, NSET=NALL / U) and the total reaction of node set
// TOOL (*NODE PRINT, NSET=TOOL, TOTALS=ONLY / RF).
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include <Eigen/Core>

namespace tt::validation {

struct CcxResult {
  std::map<long, Eigen::Vector3d> u;  // by deck node id, m
  Eigen::Vector3d tool_force = Eigen::Vector3d::Zero();  // N
};

inline CcxResult read_ccx_dat(const std::filesystem::path& dat) {
  std::ifstream in(dat);
  CcxResult r;
  std::string line;
  enum { none, disp, force } mode = none;
  while (std::getline(in, line)) {
    if (line.find("displacements (vx,vy,vz) for set NALL") != std::string::npos) {
      mode = disp;
      r.u.clear();
      continue;
    }
    if (line.find("total force (fx,fy,fz) for set TOOL") != std::string::npos) {
      mode = force;
      continue;
    }
    std::istringstream ls(line);
    if (mode == disp) {
      long id;
      double x, y, z;
      if (ls >> id >> x >> y >> z) r.u[id] = {x, y, z};
      else if (!r.u.empty() && line.find_first_not_of(" \t\r") != std::string::npos) mode = none;
    } else if (mode == force) {
      double x, y, z;
      if (ls >> x >> y >> z) {
        r.tool_force = {x, y, z};
        mode = none;
      }
    }
  }
  return r;
}

}  // namespace tt::validation
