// Serial HDF5 particle files (see particle_file.hpp).
#include "bplbm/io/particle_file.hpp"

#include <hdf5.h>

#include "bplbm/io/hdf5.hpp"
#include "bplbm/io/root_write.hpp"

namespace bplbm::io {
namespace {

/// Writes one dataset of shape (rows) or (rows, columns) and, if `unit` is not empty, its attribute "unit".
void write(hid_t file, const std::string& path, const std::string& name, hid_t type, const void* data,
           hsize_t rows, hsize_t columns, const std::string& unit) {
  const hdf5::Handle set = hdf5::write_dataset(file, name, type, rows, columns, data, path);
  if (!unit.empty()) hdf5::write_text_attribute(set.get(), "unit", unit, path, "attribute unit of " + name);
}

std::vector<double> xyz(const std::vector<double>& x, const std::vector<double>& y) {
  std::vector<double> v(3 * x.size(), 0.0);
  for (std::size_t i = 0; i < x.size(); ++i) {
    v[3 * i] = x[i];
    v[3 * i + 1] = y[i];
  }
  return v;
}

void write_bonds(hid_t file, const std::string& path, const ParticleFrame& f) {
  const hsize_t m = f.bond_a.size();
  std::vector<std::int64_t> pairs(2 * m), lines(2 * m);
  for (std::size_t k = 0; k < m; ++k) {
    pairs[2 * k] = f.bond_a[k];
    pairs[2 * k + 1] = f.bond_b[k];
    lines[2 * k] = f.bond_index_a[k];
    lines[2 * k + 1] = f.bond_index_b[k];
  }
  write(file, path, "bond_pairs", H5T_NATIVE_INT64, pairs.data(), m, 2, "particle ids");
  write(file, path, "bond_lines", H5T_NATIVE_INT64, lines.data(), m, 2, "rows of the particle datasets");
  write(file, path, "bond_normal_force", H5T_NATIVE_DOUBLE, f.bond_normal_force.data(), m, 0,
        "N (positive in compression)");
  write(file, path, "bond_state", H5T_NATIVE_INT32, f.bond_state.data(), m, 0,
        "0 intact, 1 broken in tension, 2 broken in shear");
}

}  // namespace

void write_particle_file(const std::string& path, const ParticleFrame& f, std::int64_t step, double time_s) {
  fault_point("particles", path);
  hdf5::Handle file = hdf5::create_file(path, H5P_DEFAULT, "create the file");
  const hid_t h = file.get();
  const hsize_t n = f.id.size();
  std::vector<std::int64_t> rows(n);
  for (std::size_t i = 0; i < n; ++i) rows[i] = static_cast<std::int64_t>(i);
  write(h, path, "id", H5T_NATIVE_INT64, f.id.data(), n, 0, "");
  write(h, path, "point_index", H5T_NATIVE_INT64, rows.data(), n, 0,
        "row numbers (XDMF Polyvertex topology)");
  write(h, path, "position", H5T_NATIVE_DOUBLE, xyz(f.x, f.y).data(), n, 3, "m");
  write(h, path, "velocity", H5T_NATIVE_DOUBLE, xyz(f.vx, f.vy).data(), n, 3, "m/s");
  write(h, path, "angular_velocity", H5T_NATIVE_DOUBLE, f.omega.data(), n, 0, "rad/s");
  write(h, path, "radius", H5T_NATIVE_DOUBLE, f.radius.data(), n, 0, "m");
  write(h, path, "force", H5T_NATIVE_DOUBLE, xyz(f.fx, f.fy).data(), n, 3, "N (contacts and bonds)");
  write(h, path, "external_force", H5T_NATIVE_DOUBLE, xyz(f.fx_ext, f.fy_ext).data(), n, 3,
        "N (the fluid in coupled scenes; imposed loads)");
  if (!f.bond_a.empty()) write_bonds(h, path, f);
  hdf5::write_scalar_attribute(h, "step", H5T_NATIVE_INT64, H5T_NATIVE_INT64, &step, path, "attribute step");
  hdf5::write_scalar_attribute(h, "time_s", H5T_NATIVE_DOUBLE, H5T_NATIVE_DOUBLE, &time_s, path,
                               "attribute time_s");
  hdf5::check(file.close(), path, "close the file");
}

}  // namespace bplbm::io
