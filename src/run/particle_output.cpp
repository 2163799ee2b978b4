#include "bplbm/run/particle_output.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

#include "bplbm/core/log.hpp"
#include "bplbm/io/root_write.hpp"
#include "bplbm/io/summary.hpp"

namespace bplbm::run {

void ParticleOutput::continue_after_restart(double time_s) {
  io::on_root(comm_, [&] {
    xdmf_ = std::make_unique<io::ParticleXdmfSeries>(dir_ + "/particles.xmf");
    xdmf_->load_existing(time_s);
  });
}

void ParticleOutput::write(const dem::DemSystem& system, std::int64_t step, double time_s) {
  io::on_root(comm_, [&] { write_on_root(system, step, time_s); });
}

void ParticleOutput::write_breaks(const dem::DemSystem& system) {
  io::on_root(comm_, [&] { write_breaks_on_root(system); });
}

void ParticleOutput::write_on_root(const dem::DemSystem& system, std::int64_t step, double time_s) {
  const dem::ParticleStore& p = system.particles();
  // Rows in id order, so that files of any run compare row by row.
  std::vector<std::size_t> order(p.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return p.id[a] < p.id[b]; });
  std::vector<std::int64_t> row_of(p.size());
  io::ParticleFrame f;
  for (std::size_t r = 0; r < order.size(); ++r) {
    const std::size_t i = order[r];
    row_of[i] = static_cast<std::int64_t>(r);
    f.id.push_back(p.id[i]);
    f.x.push_back(p.x[i]);
    f.y.push_back(p.y[i]);
    f.vx.push_back(p.vx[i]);
    f.vy.push_back(p.vy[i]);
    f.omega.push_back(p.omega[i]);
    f.radius.push_back(p.radius[i]);
    f.fx.push_back(p.fx[i]);
    f.fy.push_back(p.fy[i]);
    f.fx_ext.push_back(p.fx_ext[i]);
    f.fy_ext.push_back(p.fy_ext[i]);
  }
  if (system.params().bond) {
    const dem::BondModel model(*system.params().bond);
    for (const dem::Bond& b : system.bonds()) {
      const double overlap =
          p.radius[b.a] + p.radius[b.b] - std::hypot(p.x[b.b] - p.x[b.a], p.y[b.b] - p.y[b.a]);
      f.bond_a.push_back(b.id_a);
      f.bond_b.push_back(b.id_b);
      f.bond_index_a.push_back(row_of[b.a]);
      f.bond_index_b.push_back(row_of[b.b]);
      f.bond_normal_force.push_back(model.normal_force(overlap - b.rest_overlap));
      f.bond_state.push_back(0);
    }
    for (const dem::BondBreak& b : system.bond_breaks()) {
      const std::ptrdiff_t a = p.index_of(b.id_a), c = p.index_of(b.id_b);
      if (a < 0 || c < 0) continue;  // a partner has left (not possible yet: no outlets)
      f.bond_a.push_back(b.id_a);
      f.bond_b.push_back(b.id_b);
      f.bond_index_a.push_back(row_of[static_cast<std::size_t>(a)]);
      f.bond_index_b.push_back(row_of[static_cast<std::size_t>(c)]);
      f.bond_normal_force.push_back(0.0);
      f.bond_state.push_back(b.mode == dem::BondBreakMode::kTension ? 1 : 2);
    }
  }
  const std::string name = core::format("particles-%08lld.h5", static_cast<long long>(step));
  io::write_particle_file(dir_ + "/" + name, f, step, time_s);
  if (!xdmf_) xdmf_ = std::make_unique<io::ParticleXdmfSeries>(dir_ + "/particles.xmf");
  xdmf_->add(time_s, name, f.id.size(), f.bond_a.size());
}

void ParticleOutput::write_breaks_on_root(const dem::DemSystem& system) {
  const auto& breaks = system.bond_breaks();
  if (breaks_file_ && breaks.size() == breaks_written_) return;
  std::string text = "step,time_s,id_a,id_b,mode,x_m,y_m,overlap_m,shear_force_n\n";
  for (const dem::BondBreak& b : breaks) {
    text += core::format("%lld,%.17g,%lld,%lld,%s,%.17g,%.17g,%.17g,%.17g\n", static_cast<long long>(b.step),
                         b.time, static_cast<long long>(b.id_a), static_cast<long long>(b.id_b),
                         dem::bond_break_mode_name(b.mode), b.x, b.y, b.overlap, b.shear_force);
  }
  io::fault_point("bond_breaks", dir_ + "/bond_breaks.csv");
  io::write_file_atomically(dir_ + "/bond_breaks.csv", text);
  breaks_written_ = breaks.size();
  breaks_file_ = true;
}

}  // namespace bplbm::run
