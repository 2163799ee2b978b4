#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>
#include <vector>

#include "bplbm/core/log.hpp"
#include "bplbm/io/field_file.hpp"
#include "bplbm/io/root_write.hpp"
#include "bplbm/run/monitor.hpp"

namespace bplbm::run {
namespace {

io::Box io_box(const lbm::Fluid& fluid) {
  const auto& d = fluid.decomposition();
  const auto& b = d.box();
  return io::Box{d.nx(), d.ny(), b.xs, b.ys, b.xm, b.ym};
}

/// The fields of the owned box as the output writes them (SI units, row-major over the box).
struct Fields {
  std::vector<double> density, pressure, ux, uy, solid, eddy;
  std::vector<std::int32_t> type, finite;
};

Fields gather_fields(const lbm::Fluid& f, const core::Units& units, bool solid_field, bool unstable) {
  const auto& b = f.decomposition().box();
  const std::size_t n = static_cast<std::size_t>(b.xm * b.ym);
  Fields out{std::vector<double>(n),
             std::vector<double>(n),
             std::vector<double>(n),
             std::vector<double>(n),
             std::vector<double>(solid_field ? n : 0, 0.0),
             std::vector<double>(f.has_subgrid_model() ? n : 0, 0.0),
             std::vector<std::int32_t>(n),
             std::vector<std::int32_t>(unstable ? n : 0)};
  if (solid_field) {  // sum of the solid weights B per cell
    if (f.solid_field() != nullptr)
      for (std::int64_t j = 0; j < b.ym; ++j)
        for (std::int64_t i = 0; i < b.xm; ++i)
          out.solid[static_cast<std::size_t>(j * b.xm + i)] = f.solid_weight(i, j);
    for (const lbm::SolidCell& sc : f.solid_cells()) {
      const std::int64_t i = f.grid().column(sc.cell), j = f.grid().row(sc.cell);
      double w = 0.0;
      for (int s = 0; s < sc.slots; ++s) w += sc.slot[s].weight;
      out.solid[static_cast<std::size_t>(j * b.xm + i)] = w;
    }
  }
  for (std::int64_t j = 0; j < b.ym; ++j) {
    for (std::int64_t i = 0; i < b.xm; ++i) {
      const std::size_t c = static_cast<std::size_t>(j * b.xm + i);
      lbm::Moments m = f.moments(i, j);
      if (unstable) {
        const bool ok = std::isfinite(m.rho) && std::isfinite(m.ux) && std::isfinite(m.uy);
        out.finite[c] = ok ? 1 : 0;
        if (!ok) m = lbm::Moments{0.0, 0.0, 0.0};
      }
      out.density[c] = m.rho * units.rho;
      out.pressure[c] = units.gauge_pressure_from_density(m.rho);
      out.ux[c] = units.velocity_to_si(m.ux);
      out.uy[c] = units.velocity_to_si(m.uy);
      out.type[c] = f.boundaries().cell_type(i, j);
      if (!out.eddy.empty()) {
        const double nu_t = f.eddy_viscosity(i, j);
        out.eddy[c] = std::isfinite(nu_t) ? nu_t * units.h * units.h / units.dt : 0.0;
      }
    }
  }
  return out;
}

/// Copies the owned cells of plane `from` into plane `to` (same layout), converting the type.
template <class To, class From>
void copy_owned(const lbm::LocalGrid& g, const From* from, To* to) {
  for (std::int64_t j = 0; j < g.ym; ++j)
    for (std::int64_t i = 0; i < g.xm; ++i) to[g.index(i, j)] = static_cast<To>(from[g.index(i, j)]);
}

}  // namespace

FluidMonitor::FluidMonitor(lbm::Fluid& fluid, const core::Units& units, std::string output_dir,
                           std::string config_text, double max_lattice_velocity, bool solid_field)
    : fluid_(fluid),
      units_(units),
      dir_(std::move(output_dir)),
      config_text_(std::move(config_text)),
      max_lattice_velocity_(max_lattice_velocity),
      solid_field_(solid_field) {
  restarted();  // the mass drift is measured from here
}

std::pair<std::int64_t, std::int64_t> FluidMonitor::lattice() const {
  return {fluid_.decomposition().nx(), fluid_.decomposition().ny()};
}

FluidMonitor::Measure FluidMonitor::measure() const {
  const lbm::FieldStats s = fluid_.stats(max_lattice_velocity_);
  const MPI_Comm comm = fluid_.decomposition().comm();
  Measure c;
  MPI_Allreduce(&s.mass_deviation, &c.mass_deviation, 1, MPI_DOUBLE, MPI_SUM, comm);
  MPI_Allreduce(&s.max_speed, &c.max_speed, 1, MPI_DOUBLE, MPI_MAX, comm);
  const std::int64_t mine = s.bad_cell < 0 ? std::numeric_limits<std::int64_t>::max() : s.bad_cell;
  std::int64_t first = 0;
  MPI_Allreduce(&mine, &first, 1, MPI_INT64_T, MPI_MIN, comm);
  if (first != std::numeric_limits<std::int64_t>::max()) {
    c.bad_cell = first;
    double vals[2] = {mine == first ? s.bad_rho : 0.0, mine == first ? s.bad_speed : 0.0};
    double sum[2];
    MPI_Allreduce(vals, sum, 2, MPI_DOUBLE, MPI_SUM, comm);
    c.bad_rho = sum[0];
    c.bad_speed = sum[1];
  }
  return c;
}

void FluidMonitor::restarted() {
  last_ = measure();
  if (saved_reference_) {  // the drift goes on from t = 0, as in a run that was not cut
    initial_mass_ = saved_reference_->first;
    initial_deviation_ = saved_reference_->second;
    saved_reference_.reset();
    return;
  }
  const auto& d = fluid_.decomposition();
  initial_mass_ = static_cast<double>(d.nx() * d.ny()) + last_.mass_deviation;
  initial_deviation_ = last_.mass_deviation;
}

std::vector<std::string> FluidMonitor::columns() const {
  return {"mass_drift", "max_speed_m_s", "max_speed_lattice"};
}

std::vector<double> FluidMonitor::values() const {
  return {drift(), units_.velocity_to_si(last_.max_speed), last_.max_speed};
}

CheckResult FluidMonitor::check(std::int64_t step) {
  last_ = measure();
  if (last_.bad_cell < 0) {
    for (const auto& extra : checks_) {
      CheckResult r = extra(step);
      if (!r.failure.empty()) return r;
    }
    return {};
  }
  const std::int64_t nx = fluid_.decomposition().nx();
  return {
      core::format("numerical instability at step %lld (t = %.6g s): cell (%lld, %lld) has density %.6g "
                   "and |u| = %.6g (lattice; limit run.max_lattice_velocity = %.3g)",
                   static_cast<long long>(step), time_s(step), static_cast<long long>(last_.bad_cell % nx),
                   static_cast<long long>(last_.bad_cell / nx), last_.bad_rho * units_.rho, last_.bad_speed,
                   max_lattice_velocity_),
      true};
}

void FluidMonitor::write(std::int64_t step, bool failed, bool) {
  const lbm::Fluid& f = fluid_;
  const Fields v = gather_fields(f, units_, solid_field_, failed);
  const std::string name = core::format("fields-%08lld.h5", static_cast<long long>(step));
  const std::ptrdiff_t s = f.decomposition().box().xm;
  {
    io::FieldFile file = io::FieldFile::create(f.decomposition().comm(), dir_ + "/" + name, io_box(f));
    file.write_scalar("density", io::LocalField{v.density.data(), s});
    file.write_scalar("pressure", io::LocalField{v.pressure.data(), s});
    file.write_vector2("velocity", io::LocalField{v.ux.data(), s}, io::LocalField{v.uy.data(), s});
    file.write_int32("cell_type", v.type.data(), s);
    if (solid_field_) {
      file.write_scalar("solid_weight", io::LocalField{v.solid.data(), s});
      file.set_attribute("solid_weight", "meaning",
                         "sum of the solid weights B of the cell (coupling.weighting)");
    }
    if (!v.eddy.empty()) {
      file.write_scalar("eddy_viscosity", io::LocalField{v.eddy.data(), s});
      file.set_attribute("eddy_viscosity", "unit", "m^2/s");
      file.set_attribute("eddy_viscosity", "meaning",
                         "the subgrid model's eddy viscosity nu_t (fluid.les; docs/model.md §3.6)");
    }
    if (failed) {
      file.write_int32("finite", v.finite.data(), s);
      file.set_attribute("finite", "meaning",
                         "0 where the state is NaN or Inf (written as 0 in the other fields)");
    }
    file.set_attribute("density", "unit", "kg/m^3");
    file.set_attribute("pressure", "unit", "Pa (gauge)");
    file.set_attribute("velocity", "unit", "m/s");
    file.set_attribute("cell_type", "meaning", lbm::cell_type_legend());
    file.set_attribute("/", "step", step);
    file.set_attribute("/", "time_s", time_s(step));
    file.set_attribute("/", "h_m", units_.h);
    file.set_attribute("/", "dt_s", units_.dt);
    file.set_attribute("/", "config", config_text_);
    file.close();
  }
  io::on_root(fluid_.decomposition().comm(), [&] {  // rank 0 keeps the index; every rank learns the outcome
    if (!xdmf_) {
      xdmf_ = std::make_unique<io::XdmfSeries>(dir_ + "/fields.xmf", f.decomposition().nx(),
                                               f.decomposition().ny(), units_.h);
      if (restarted_) xdmf_->load_existing(time_s(step));  // keep the outputs before the restart
    }
    std::vector<io::XdmfField> attributes = {{"density", "density", false},
                                             {"pressure", "pressure", false},
                                             {"velocity", "velocity", true},
                                             {"cell_type", "cell_type", false, true}};
    if (solid_field_) attributes.push_back({"solid_weight", "solid_weight", false});
    if (f.has_subgrid_model()) attributes.push_back({"eddy_viscosity", "eddy_viscosity", false});
    if (failed) attributes.push_back({"finite", "finite", false, true});
    xdmf_->add(time_s(step), name, attributes);
  });
}

void FluidMonitor::write_checkpoint(const std::string& path, const io::CheckpointHeader& header,
                                    const std::vector<std::pair<std::string, io::ArrayGroup>>& groups) {
  const lbm::LocalGrid& g = fluid_.grid();
  // Written in double either way (single-precision values convert exactly); the stored configuration
  // names the precision, and a restart keeps it (fluid.precision is a physics key).
  std::array<io::LocalField, 9> fields;
  std::vector<double> converted;
  fluid_.visit_current([&](const auto& p) {
    if constexpr (std::is_same_v<lbm::PlaneValue<std::decay_t<decltype(p)>>, double>) {
      for (int k = 0; k < 9; ++k) fields[k] = io::LocalField{p[k] + g.index(0, 0), g.stride};
    } else {
      const std::size_t plane = static_cast<std::size_t>(g.plane);
      converted.resize(9 * plane);
      for (int k = 0; k < 9; ++k) {
        double* out = converted.data() + static_cast<std::size_t>(k) * plane;
        copy_owned(g, p[k], out);
        fields[k] = io::LocalField{out + g.index(0, 0), g.stride};
      }
    }
  });
  // The mass drift's reference travels too (group "fluid_monitor"), so that a continued run's series
  // equals a straight one's.
  std::vector<std::pair<std::string, io::ArrayGroup>> all = groups;
  io::ArrayGroup reference;
  reference.real_scalars["initial_mass"] = initial_mass_;
  reference.real_scalars["initial_mass_deviation"] = initial_deviation_;
  all.emplace_back("fluid_monitor", std::move(reference));
  io::write_checkpoint(fluid_.decomposition().comm(), path, io_box(fluid_), header, fields, all);
}

void FluidMonitor::validate_restart(const std::string& path, const io::CheckpointHeader& header) {
  const auto [nx, ny] = lattice();
  if (header.nx != nx || header.ny != ny) {
    throw core::InputError(
        core::format("%s: checkpoint lattice is %lld x %lld but the input asks for %lld x %lld", path.c_str(),
                     static_cast<long long>(header.nx), static_cast<long long>(header.ny),
                     static_cast<long long>(nx), static_cast<long long>(ny)));
  }
}

void FluidMonitor::read_restart(const std::string& path, const io::CheckpointHeader&) {
  const lbm::LocalGrid& g = fluid_.grid();
  fluid_.visit_current([&](const auto& p) {
    std::array<io::LocalFieldMut, 9> fields;
    if constexpr (std::is_same_v<lbm::PlaneValue<std::decay_t<decltype(p)>>, double>) {
      for (int k = 0; k < 9; ++k) fields[k] = io::LocalFieldMut{p[k] + g.index(0, 0), g.stride};
      io::read_checkpoint_populations(fluid_.decomposition().comm(), path, io_box(fluid_), fields);
    } else {
      // The file holds the single-precision values in double: they convert back exactly.
      const std::size_t plane = static_cast<std::size_t>(g.plane);
      std::vector<double> read(9 * plane, 0.0);
      for (int k = 0; k < 9; ++k)
        fields[k] =
            io::LocalFieldMut{read.data() + static_cast<std::size_t>(k) * plane + g.index(0, 0), g.stride};
      io::read_checkpoint_populations(fluid_.decomposition().comm(), path, io_box(fluid_), fields);
      for (int k = 0; k < 9; ++k) copy_owned(g, read.data() + static_cast<std::size_t>(k) * plane, p[k]);
    }
  });
  const io::ArrayGroup reference = io::read_array_group(path, "fluid_monitor");
  saved_reference_ =
      std::make_pair(reference.real_scalar("initial_mass"), reference.real_scalar("initial_mass_deviation"));
  restarted_ = true;
}

std::string FluidMonitor::rate(double seconds, std::int64_t steps) const {
  const auto& d = fluid_.decomposition();
  const double cells = static_cast<double>(d.nx() * d.ny());
  return core::format("%.1f MLUPS", seconds > 0.0 ? cells * static_cast<double>(steps) / seconds / 1e6 : 0.0);
}

std::string FluidMonitor::state_text() const {
  return core::format("max|u| = %.4g (lattice)  mass drift = %.3g", last_.max_speed, drift());
}

void FluidMonitor::summarise(io::Summary& summary, double compute_s, std::int64_t steps) const {
  const auto& d = fluid_.decomposition();
  const std::int64_t cells = d.nx() * d.ny();
  summary.set("process_grid", core::format("%d x %d", d.procs_x(), d.procs_y()));
  summary.set("cells", cells);
  summary.set("mlups", compute_s > 0.0
                           ? static_cast<double>(cells) * static_cast<double>(steps) / compute_s / 1e6
                           : 0.0);
  summary.set("mass_drift", drift());
  summary.set("max_speed_m_s", units_.velocity_to_si(last_.max_speed));
  summary.set("halo_bytes_per_step_rank0", static_cast<std::int64_t>(fluid_.halo_bytes()));
}

}  // namespace bplbm::run
