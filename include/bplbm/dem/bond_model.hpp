// Bond laws for the cement between bonded pairs (Wang et al. 2019, eqs. 6-7; docs/model.md §6.5-6.6), chosen
// by name. Kernel part (compute, elastic_energy) inline: no MPI, no I/O, no allocation. Sign conventions:
// kinematics.hpp; the bond's rest state is the touching pair (overlap 0), as in Wang et al. (2019), unless a
// bond is created with its current overlap as rest state (Bond::rest_overlap; LAMMPS' BPM bonds store their
// length at creation the same way): the laws then see delta - rest_overlap.
#pragma once

#include <cmath>
#include <cstdint>
#include <optional>
#include <string>

#include "bplbm/core/name_table.hpp"
#include "bplbm/dem/kinematics.hpp"

namespace bplbm::dem {

enum class BondLaw {
  kLinearSoftening,
};
/// The bond laws by name (key bond.model, whose "none" means no bonds).
inline constexpr core::NameTable<BondLaw, 1> kBondLaws{{
    {"linear-softening", BondLaw::kLinearSoftening,
     "elastic up to delta_1 = -F_bn / K_n^b, then softening linearly to a break at delta_2; Wang et al. "
     "2019, eqs. 6-7"},
}};
static_assert(core::names_are_unique(kBondLaws));
/// Throws std::invalid_argument for an unknown name, listing the known ones.
BondLaw bond_law_from_name(const std::string& name);
const char* bond_law_name(BondLaw law);  // kBondLaws' name

/// Parameters of the linear-softening bond (Wang et al. 2019: F_bn = 5 N, K = 2e7 N/m, xi = 0.5).
struct BondParams {
  BondLaw law = BondLaw::kLinearSoftening;
  double k_n = 0.0;                        // K_n^b [N/m], > 0
  double k_t = 0.0;                        // K_t^b [N/m], >= 0
  double tensile_strength = 0.0;           // critical normal force F_bn [N], > 0
  std::optional<double> shear_strength{};  // critical shear force F_bt [N], > 0; unset: F_bn
  double shear_friction = 0.0;   // mu_b [-], >= 0: the shear strength grows by mu_b F_n^b in compression
  double softening_ratio = 2.0;  // delta_2 / delta_1 [-], >= 1 (1: brittle, breaks at delta_1)
  double damping_ratio = 0.0;    // xi [-], >= 0: normal dashpot 2 xi sqrt(m* K_n^b)

  /// Throws std::invalid_argument naming the offending parameter.
  void validate() const;
  double shear_strength_value() const { return shear_strength.value_or(tensile_strength); }
};

/// A bond between particles a < b (by global id). `history` is the tangential elongation s [m].
struct Bond {
  std::int64_t id_a = 0, id_b = 0;  // global ids, id_a < id_b
  std::int32_t a = -1, b = -1;      // local indices (refreshed when the store's layout changes)
  Vec2 history{};
  double rest_overlap = 0.0;  // overlap [m] at which the bond carries no normal force (0: touching)
};

enum class BondBreakMode : std::uint8_t { kTension, kShear };
const char* bond_break_mode_name(BondBreakMode mode);  // "tension" | "shear"

/// One bond failure, for the bond-failure pattern (Wang et al. 2019, Fig. 8).
struct BondBreak {
  std::int64_t step = 0;  // step in which it broke (forces at the end of that step)
  double time = 0.0;      // [s]
  std::int64_t id_a = 0, id_b = 0;
  BondBreakMode mode = BondBreakMode::kTension;
  double x = 0.0, y = 0.0;   // middle of the cement between the two surfaces [m]
  double overlap = 0.0;      // delta - rest_overlap at failure [m] (the bond's own deformation)
  double shear_force = 0.0;  // |F_t| at failure [N]
};

enum class BondState : std::uint8_t { kIntact, kBrokenTension, kBrokenShear };

struct BondResult {
  PairForce force;  // zero when broken
  BondState state = BondState::kIntact;
  double shear_force = 0.0;  // |F_t| [N], also when it broke in shear
};

class BondModel {
 public:
  /// Validates the parameters (throws std::invalid_argument).
  explicit BondModel(const BondParams& params);
  const BondParams& params() const { return params_; }
  double max_stiffness() const { return std::fmax(params_.k_n, params_.k_t); }
  /// delta_1 = -F_bn / K_n^b [m]: end of the elastic branch in tension.
  double delta_1() const { return delta_1_; }
  /// delta_2 = ratio delta_1 [m]: the bond breaks in tension when delta <= delta_2.
  double delta_2() const { return delta_2_; }

  /// Elastic normal force [N] (positive repulsive) as a function of the overlap:
  ///  F = K delta for delta >= delta_1; F = K delta_1 + K_sf (delta - delta_1) for delta_2 < delta < delta_1,
  ///  K_sf = K delta_1 / (delta_1 - delta_2) so that F(delta_2) = 0 (linear softening; Wang et al. 2019,
  ///  eq. 6).
  double normal_force(double delta) const {
    if (delta >= delta_1_) return params_.k_n * delta;
    return params_.k_n * delta_1_ + k_softening_ * (delta - delta_1_);
  }

  /// Force on b, advancing the tangential history over dt [s]. Breaks in tension when delta <= delta_2, in
  /// shear when |F_t| = K_t^b |s| > F_bt + mu_b max(0, F_n^b) (Wang et al. 2019, eq. 7, caps F_t at mu F_n^b,
  /// which has no meaning in tension: here a cohesion F_bt plus, with shear_friction mu_b > 0, a friction
  /// term of the elastic compressive bond force). The normal dashpot acts on both branches; a tangential
  /// dashpot 2 xi sqrt(m* K_t^b) on the sliding velocity. No moment is transmitted beyond the tangential
  /// force's.
  BondResult compute(const PairKinematics& k, Vec2& history, double dt) const {
    BondResult r;
    if (k.overlap <= delta_2_) {
      r.state = BondState::kBrokenTension;
      return r;
    }
    history -= dot(history, k.n) * k.n;
    history += dt * k.vt;
    r.shear_force = params_.k_t * norm(history);
    const double elastic = normal_force(k.overlap);
    if (r.shear_force > shear_strength_ + params_.shear_friction * std::fmax(elastic, 0.0)) {
      r.state = BondState::kBrokenShear;
      return r;
    }
    const double damping = 2.0 * params_.damping_ratio * std::sqrt(k.reduced_mass * params_.k_n);
    const double fn = elastic + damping * k.overlap_rate;
    // The tangential spring is damped with the same ratio: undamped, the bond's shear and the discs' spins
    // form oscillators that any forcing (the fluid's) pumps until the bond fails in shear.
    const double damping_t = 2.0 * params_.damping_ratio * std::sqrt(k.reduced_mass * params_.k_t);
    r.force = PairForce{fn * k.n - params_.k_t * history - damping_t * k.vt, fn};
    return r;
  }

  /// Elastic energy [J]: the integral of the normal force from 0 to delta plus K_t^b |s|^2 / 2.
  double elastic_energy(double delta, Vec2 history) const {
    const double k = params_.k_n;
    double e;
    if (delta >= delta_1_) {
      e = 0.5 * k * delta * delta;
    } else {
      const double d = delta - delta_1_;
      e = 0.5 * k * delta_1_ * delta_1_ + k * delta_1_ * d + 0.5 * k_softening_ * d * d;
    }
    return e + 0.5 * params_.k_t * norm2(history);
  }

 private:
  BondParams params_;
  double delta_1_, delta_2_, k_softening_, shear_strength_;
};

}  // namespace bplbm::dem
