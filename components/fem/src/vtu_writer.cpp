#include "tissuetrack/fem/vtu.hpp"

#include <cmath>
#include <fstream>

#include "tissuetrack/fem/model.hpp"

namespace tt::fem {
namespace {

constexpr int kVtkTetra = 10;

void check(const VtuField& f, std::size_t count, const char* kind, const std::filesystem::path& file) {
  if (f.components < 1 || f.values.size() != count * static_cast<std::size_t>(f.components)) {
    throw ModelError(file.string() + ": " + kind + " field '" + f.name + "' has " + std::to_string(f.values.size()) +
                     " values, expected " + std::to_string(count) + " x " + std::to_string(f.components));
  }
  if (f.name.empty() || f.name.find_first_of("\"<>&") != std::string::npos) {
    throw ModelError(file.string() + ": " + kind + " field name '" + f.name + "' is empty or has XML special characters");
  }
}

void write_fields(std::ofstream& out, const std::vector<VtuField>& fields) {
  for (const auto& f : fields) {
    out << "        <DataArray type=\"Float64\" Name=\"" << f.name << "\" NumberOfComponents=\"" << f.components
        << "\" format=\"ascii\">\n";
    for (std::size_t i = 0; i < f.values.size(); ++i) {
      // ParaView's ASCII reader does not take "nan"/"inf"; write them as such is unreadable.
      const double v = std::isfinite(f.values[i]) ? f.values[i] : 0.0;
      out << v << (((i + 1) % static_cast<std::size_t>(f.components) == 0) ? '\n' : ' ');
    }
    out << "        </DataArray>\n";
  }
}

}  // namespace

void write_vtu(const std::filesystem::path& file, std::span<const Eigen::Vector3d> nodes_m,
               std::span<const std::array<std::int32_t, 4>> tets, const std::vector<VtuField>& point_data,
               const std::vector<VtuField>& cell_data) {
  for (const auto& f : point_data) check(f, nodes_m.size(), "point", file);
  for (const auto& f : cell_data) check(f, tets.size(), "cell", file);
  for (std::size_t e = 0; e < tets.size(); ++e) {
    for (auto v : tets[e]) {
      if (v < 0 || static_cast<std::size_t>(v) >= nodes_m.size()) {
        throw ModelError(file.string() + ": element " + std::to_string(e) + " refers to node " + std::to_string(v) +
                         " of " + std::to_string(nodes_m.size()));
      }
    }
  }
  std::ofstream out(file);
  if (!out) throw ModelError(file.string() + ": cannot be opened for writing");
  out.precision(17);
  out << "<?xml version=\"1.0\"?>\n"
         "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
         "  <UnstructuredGrid>\n"
      << "    <Piece NumberOfPoints=\"" << nodes_m.size() << "\" NumberOfCells=\"" << tets.size() << "\">\n";
  out << "      <PointData>\n";
  write_fields(out, point_data);
  out << "      </PointData>\n      <CellData>\n";
  write_fields(out, cell_data);
  out << "      </CellData>\n      <Points>\n"
         "        <DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (const auto& p : nodes_m) out << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
  out << "        </DataArray>\n      </Points>\n      <Cells>\n"
         "        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
  for (const auto& t : tets) out << t[0] << ' ' << t[1] << ' ' << t[2] << ' ' << t[3] << '\n';
  out << "        </DataArray>\n        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
  for (std::size_t e = 0; e < tets.size(); ++e) out << 4 * (e + 1) << '\n';
  out << "        </DataArray>\n        <DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n";
  for (std::size_t e = 0; e < tets.size(); ++e) out << kVtkTetra << '\n';
  out << "        </DataArray>\n      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n";
  out.flush();
  if (!out) throw ModelError(file.string() + ": write error");
}

}  // namespace tt::fem
