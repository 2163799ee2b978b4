#include "bplbm/dem/contact_model.hpp"

#include <stdexcept>

namespace bplbm::dem {

ContactLaw contact_law_from_name(const std::string& name) {
  return core::value_of(kContactLaws, name, "contact law");
}

const char* contact_law_name(ContactLaw law) { return core::name_of(kContactLaws, law); }

void ContactParams::validate() const {
  auto fail = [](const char* what) { throw std::invalid_argument(std::string("contact law: ") + what); };
  if (!(k_n > 0.0) || !std::isfinite(k_n)) fail("k_n must be positive and finite [N/m]");
  if (!(k_t >= 0.0) || !std::isfinite(k_t)) fail("k_t must be >= 0 and finite [N/m]");
  if (!(damping_ratio >= 0.0) || !std::isfinite(damping_ratio)) fail("damping ratio must be >= 0 and finite");
  if (!(friction >= 0.0) || !std::isfinite(friction)) fail("friction coefficient must be >= 0 and finite");
}

ContactModel::ContactModel(const ContactParams& params) : params_(params) { params_.validate(); }

}  // namespace bplbm::dem
