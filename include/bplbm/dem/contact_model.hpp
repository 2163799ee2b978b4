// Contact laws for unbonded pairs and particle-wall contacts (docs/model.md §6.3-6.4), chosen by name. Kernel
// part (compute, elastic_energy) inline: no MPI, no I/O, no allocation. Sign conventions: kinematics.hpp.
#pragma once

#include <algorithm>
#include <cmath>
#include <string>

#include "bplbm/core/name_table.hpp"
#include "bplbm/dem/kinematics.hpp"

namespace bplbm::dem {

enum class ContactLaw {
  kLinearSpringDashpot,
};
/// The contact laws by name (key contact.model).
inline constexpr core::NameTable<ContactLaw, 1> kContactLaws{{
    {"linear-spring-dashpot", ContactLaw::kLinearSpringDashpot,
     "linear normal spring and dashpot, tangential spring with a Coulomb cap; Cundall & Strack 1979"},
}};
static_assert(core::names_are_unique(kContactLaws));
/// Throws std::invalid_argument for an unknown name, listing the known ones.
ContactLaw contact_law_from_name(const std::string& name);
const char* contact_law_name(ContactLaw law);  // kContactLaws' name

/// Parameters of the linear spring-dashpot law (Cundall & Strack 1979; the values of Wang et al. 2019:
/// k_n = k_t = 5e7 N/m, xi = 0.5, mu = 0.1).
struct ContactParams {
  ContactLaw law = ContactLaw::kLinearSpringDashpot;
  double k_n = 0.0;            // normal stiffness [N/m], > 0
  double k_t = 0.0;            // tangential stiffness [N/m], >= 0
  double damping_ratio = 0.0;  // xi [-], >= 0: c_n = 2 xi sqrt(m* k_n)
  double friction = 0.0;       // Coulomb coefficient mu [-], >= 0
  /// Clamp the normal force at zero (no attraction while the dashpot pulls at the end of a contact). With
  /// the clamp the contact ends when the force vanishes, slightly before the overlap does, and the
  /// restitution is higher than exp(-pi xi / sqrt(1 - xi^2)) (Schwager & Poeschel 2007); without it the law
  /// is the linear oscillator whose restitution that formula gives.
  bool no_tension = true;

  /// Throws std::invalid_argument naming the offending parameter.
  void validate() const;
};

/// A contact law acting on one pair. `history` is the tangential spring elongation s [m] of b relative to a,
/// kept per contact and zeroed by the caller when the contact opens.
class ContactModel {
 public:
  /// Validates the parameters (throws std::invalid_argument).
  explicit ContactModel(const ContactParams& params);
  const ContactParams& params() const { return params_; }
  /// Largest stiffness [N/m], for the critical time step.
  double max_stiffness() const { return std::max(params_.k_n, params_.k_t); }

  /// Force on b for a pair in contact (overlap > 0), advancing the history over dt [s].
  ///  normal:     F_n = k_n delta + c_n delta', c_n = 2 xi sqrt(m* k_n) (clamped at 0 if no_tension);
  ///  tangential: s <- s - (s.n) n (keep the part in the current tangent plane), s <- s + vt dt,
  ///              F_t = -k_t s, and if |F_t| > mu max(F_n, 0) the history is scaled back so that
  ///              |F_t| = mu F_n (sliding).
  PairForce compute(const PairKinematics& k, Vec2& history, double dt) const {
    const ContactParams& c = params_;
    const double damping = 2.0 * c.damping_ratio * std::sqrt(k.reduced_mass * c.k_n);
    double fn = c.k_n * k.overlap + damping * k.overlap_rate;
    if (c.no_tension) fn = std::max(fn, 0.0);
    history -= dot(history, k.n) * k.n;
    history += dt * k.vt;
    const double cap = c.friction * std::max(fn, 0.0);
    const double ft = c.k_t * norm(history);
    if (ft > cap) history *= cap / ft;
    return PairForce{fn * k.n - c.k_t * history, fn};
  }

  /// Elastic energy stored in a contact [J]: k_n delta^2 / 2 + k_t |s|^2 / 2 (0 when open).
  double elastic_energy(double overlap, Vec2 history) const {
    if (overlap <= 0.0) return 0.0;
    return 0.5 * params_.k_n * overlap * overlap + 0.5 * params_.k_t * norm2(history);
  }

 private:
  ContactParams params_;
};

}  // namespace bplbm::dem
