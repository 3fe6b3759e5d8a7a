#include "outputs_vtk.h"

#include <cstdio>
#include <fstream>

namespace cleave::run {

Result<void> writeSurfaceVtu(const std::string& path, const FrameSurface& s) {
  std::ofstream out(path);
  if (!out) return Error{path + ": cannot create"};
  out.precision(9);
  const std::size_t nt = s.triangles.size();
  out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
      << "<UnstructuredGrid>\n<Piece NumberOfPoints=\"" << s.positions.size() << "\" NumberOfCells=\"" << nt << "\">\n"
      << "<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (const Vec3& p : s.positions) out << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
  out << "</DataArray>\n</Points>\n<PointData Normals=\"normal\">\n"
      << "<DataArray type=\"Float32\" Name=\"normal\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (const Vec3& n : s.normals) out << float(n.x()) << ' ' << float(n.y()) << ' ' << float(n.z()) << '\n';
  out << "</DataArray>\n</PointData>\n<CellData Scalars=\"fracture\">\n"
      << "<DataArray type=\"UInt8\" Name=\"fracture\" format=\"ascii\">\n";
  for (std::size_t t = 0; t < nt; ++t) out << (s.kind[t] == SurfaceFaceKind::Fracture ? "1\n" : "0\n");
  out << "</DataArray>\n<DataArray type=\"Int32\" Name=\"fragment\" format=\"ascii\">\n";
  for (std::size_t t = 0; t < nt; ++t) out << s.fragment[t] << '\n';
  out << "</DataArray>\n<DataArray type=\"Int32\" Name=\"body\" format=\"ascii\">\n";
  for (std::size_t t = 0; t < nt; ++t) out << s.body[t] << '\n';
  out << "</DataArray>\n</CellData>\n<Cells>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
  for (const Tri& t : s.triangles) out << t[0] << ' ' << t[1] << ' ' << t[2] << '\n';
  out << "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
  for (std::size_t t = 0; t < nt; ++t) out << 3 * (t + 1) << '\n';
  out << "</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n";
  for (std::size_t t = 0; t < nt; ++t) out << "5\n";  // VTK_TRIANGLE
  out << "</DataArray>\n</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n";
  out.close();
  if (!out) return Error{path + ": write failed"};
  return {};
}

Result<void> VtkSeries::add(int frame, double time, const FrameSurface& surface) {
  char name[64];
  std::snprintf(name, sizeof name, "_%04d.vtu", frame);
  const std::string file = stem_ + name;
  if (auto w = writeSurfaceVtu(folder_ + "/" + file, surface); !w) return w;
  entries_.emplace_back(time, file);
  const std::string pvd = folder_ + "/" + stem_ + ".pvd";
  std::ofstream out(pvd);
  out.precision(17);
  out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n";
  for (const auto& [t, f] : entries_) out << "<DataSet timestep=\"" << t << "\" part=\"0\" file=\"" << f << "\"/>\n";
  out << "</Collection>\n</VTKFile>\n";
  out.close();
  if (!out) return Error{pvd + ": write failed"};
  return {};
}

}  // namespace cleave::run
