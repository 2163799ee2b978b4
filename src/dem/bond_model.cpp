#include "bplbm/dem/bond_model.hpp"

#include <stdexcept>

namespace bplbm::dem {

BondLaw bond_law_from_name(const std::string& name) { return core::value_of(kBondLaws, name, "bond law"); }

const char* bond_law_name(BondLaw law) { return core::name_of(kBondLaws, law); }

const char* bond_break_mode_name(BondBreakMode mode) {
  return mode == BondBreakMode::kTension ? "tension" : "shear";
}

void BondParams::validate() const {
  auto fail = [](const char* what) { throw std::invalid_argument(std::string("bond law: ") + what); };
  if (!(k_n > 0.0) || !std::isfinite(k_n)) fail("K_n must be positive and finite [N/m]");
  if (!(k_t >= 0.0) || !std::isfinite(k_t)) fail("K_t must be >= 0 and finite [N/m]");
  if (!(tensile_strength > 0.0) || !std::isfinite(tensile_strength))
    fail("tensile strength F_bn must be positive and finite [N]");
  if (shear_strength && (!(*shear_strength > 0.0) || !std::isfinite(*shear_strength)))
    fail("shear strength F_bt must be positive and finite [N]");
  if (!(shear_friction >= 0.0) || !std::isfinite(shear_friction))
    fail("shear friction must be >= 0 and finite");
  if (!(softening_ratio >= 1.0) || !std::isfinite(softening_ratio))
    fail("softening ratio delta_2/delta_1 must be >= 1 and finite");
  if (!(damping_ratio >= 0.0) || !std::isfinite(damping_ratio)) fail("damping ratio must be >= 0 and finite");
}

BondModel::BondModel(const BondParams& params) : params_(params) {
  params_.validate();
  delta_1_ = -params_.tensile_strength / params_.k_n;
  delta_2_ = params_.softening_ratio * delta_1_;
  // Brittle (ratio 1): no softening branch is ever evaluated, since the bond breaks at delta <= delta_1.
  k_softening_ = params_.softening_ratio > 1.0 ? params_.k_n * delta_1_ / (delta_1_ - delta_2_) : 0.0;
  shear_strength_ = params_.shear_strength_value();
}

}  // namespace bplbm::dem
