// Conversion between physical SI units and lattice units (docs/model.md §1.1):
// c_s^2 = h^2 / (3 dt^2), nu = c_s^2 (tau - 1/2) dt, p = c_s^2 rho.
#pragma once

namespace bplbm::core {

/// Lattice <-> SI conversion for one lattice spacing h [m], time step dt [s] and reference density rho
/// [kg/m^3].
struct Units {
  double h = 1.0;    // m
  double dt = 1.0;   // s
  double rho = 1.0;  // kg/m^3

  /// tau from the kinematic viscosity nu [m^2/s]: tau = 1/2 + 3 nu dt / h^2.
  double tau_from_viscosity(double nu) const { return 0.5 + 3.0 * nu * dt / (h * h); }
  /// dt [s] that gives relaxation time tau for viscosity nu: dt = (tau - 1/2) h^2 / (3 nu).
  static double dt_from_tau(double tau, double nu, double h) { return (tau - 0.5) * h * h / (3.0 * nu); }

  double velocity_to_lattice(double u_m_s) const { return u_m_s * dt / h; }
  double velocity_to_si(double u_lattice) const { return u_lattice * h / dt; }
  double acceleration_to_lattice(double a_m_s2) const { return a_m_s2 * dt * dt / h; }
  /// Physical speed of sound squared [m^2/s^2].
  double cs2_si() const { return h * h / (3.0 * dt * dt); }
  /// Lattice density for a pressure p [Pa] relative to the reference (gauge): rho_l = 1 + p / (rho c_s^2).
  double density_from_gauge_pressure(double p_pa) const { return 1.0 + p_pa / (rho * cs2_si()); }
  /// Gauge pressure [Pa] of a lattice density.
  double gauge_pressure_from_density(double rho_lattice) const {
    return (rho_lattice - 1.0) * rho * cs2_si();
  }
  /// Force per metre of depth [N/m] from a 2D lattice force: F = F_l rho h^3 / dt^2 (docs/model.md §1.1).
  double force_per_depth_to_si(double f_lattice) const { return f_lattice * rho * h * h * h / (dt * dt); }
};

}  // namespace bplbm::core
