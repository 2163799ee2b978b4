#include "bplbm/lbm/fluid.hpp"

#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <vector>

#include "bplbm/lbm/stream_collide.hpp"

namespace bplbm::lbm {
namespace {

template <class T>
ConstPlanesOf<T> as_const(const PlanesOf<T>& p) {
  ConstPlanesOf<T> c;
  for (int k = 0; k < d2q9::kQ; ++k) c[k] = p[k];
  return c;
}

/// The zeroth and first moments of the stored populations of plane offset c.
template <class T>
void sums_at(const PlanesOf<T>& p, std::ptrdiff_t c, double& drho, double& jx, double& jy) {
  drho = jx = jy = 0.0;
  for (int k = 0; k < d2q9::kQ; ++k) {
    const double f = p[k][c];
    drho += f;
    jx += d2q9::kEx[k] * f;
    jy += d2q9::kEy[k] * f;
  }
}

/// A cell's density and velocity from sums_at()'s sums. The post-collision momentum carries the whole
/// force; the step's velocity is the half-way value.
inline Moments moments_of(double drho, double jx, double jy, double fx, double fy) {
  const double rho = 1.0 + drho;
  return Moments{rho, (jx - 0.5 * fx) / rho, (jy - 0.5 * fy) / rho};
}

}  // namespace

const char* collision_name(const CollisionModel& model) {
  static_assert(std::is_same_v<std::variant_alternative_t<0, CollisionModel>, Bgk> &&
                std::is_same_v<std::variant_alternative_t<1, CollisionModel>, Trt> &&
                std::is_same_v<std::variant_alternative_t<2, CollisionModel>, Mrt> &&
                std::is_same_v<std::variant_alternative_t<3, CollisionModel>, Rr>);  // kCollisionOperators
  return core::name_of(kCollisionOperators, static_cast<CollisionOperator>(model.index()));
}

Fluid::AnyPopulations Fluid::make_populations(Precision precision, const LocalGrid& grid) {
  if (precision == Precision::kSingle) return AnyPopulations(std::in_place_type<PopulationsOf<float>>, grid);
  return AnyPopulations(std::in_place_type<PopulationsOf<double>>, grid);
}

Fluid::Fluid(const parallel::Decomposition& dec, const FluidParams& params, const SideSpecs& sides)
    : decomposition_(dec),
      params_(params),
      populations_(make_populations(params.precision, LocalGrid::make(dec.box().xm, dec.box().ym))),
      halo_(dec, grid(), params.precision),
      boundaries_(dec, grid(), sides),
      forced_(params.force_x != 0.0 || params.force_y != 0.0) {}

void Fluid::initialise(const std::function<Moments(std::int64_t, std::int64_t)>& state,
                       const std::function<void(std::int64_t, std::int64_t, const Moments&, double*)>& neq) {
  std::visit([&](auto& populations) { initialise_planes(populations.current(), state, neq); }, populations_);
}

template <class T>
void Fluid::initialise_planes(
    const PlanesOf<T>& p, const std::function<Moments(std::int64_t, std::int64_t)>& state,
    const std::function<void(std::int64_t, std::int64_t, const Moments&, double*)>& neq) {
  const LocalGrid& g = grid();
  const auto& box = decomposition_.box();
  for (std::int64_t j = 0; j < g.ym; ++j) {
    for (std::int64_t i = 0; i < g.xm; ++i) {
      const Moments m = state(box.xs + i, box.ys + j);
      double f[d2q9::kQ];
      for (int k = 0; k < d2q9::kQ; ++k) f[k] = d2q9::equilibrium_shifted(k, m.rho, m.ux, m.uy);
      if (neq) neq(box.xs + i, box.ys + j, m, f);
      for (int k = 0; k < d2q9::kQ; ++k) p[k][g.index(i, j)] = static_cast<T>(f[k]);
    }
  }
  const double fx = params_.force_x, fy = params_.force_y;
  std::visit(
      [&](const auto& op) {
        // The state above is defined with u = (sum f e + F/2) / rho; shift the populations' momentum by -F/2
        // so that the forced collision sees exactly that velocity.
        if (forced_) {
          for (std::int64_t j = 0; j < g.ym; ++j) {
            for (std::int64_t i = 0; i < g.xm; ++i) {
              for (int k = 1; k < d2q9::kQ; ++k) {
                p[k][g.index(i, j)] =
                    static_cast<T>(p[k][g.index(i, j)] -
                                   0.5 * 3.0 * d2q9::kWeight[k] * (d2q9::kEx[k] * fx + d2q9::kEy[k] * fy));
              }
            }
          }
          collide_in_place<std::decay_t<decltype(op)>, true, T>(p, g, op, fx, fy);
        } else {
          collide_in_place<std::decay_t<decltype(op)>, false, T>(p, g, op, fx, fy);
        }
      },
      params_.collision);
}

void Fluid::stream_collide() {
  std::visit([&](auto& populations) { stream_collide_planes(populations); }, populations_);
}

template <class T>
void Fluid::stream_collide_planes(PopulationsOf<T>& populations) {
  const LocalGrid& g = grid();
  const ConstPlanesOf<T> src = as_const(populations.current());
  const PlanesOf<T>& dst = populations.next();
  const double fx = params_.force_x, fy = params_.force_y;
  const std::vector<ZouHeNode>& nodes = boundaries_.zou_he_nodes();
  std::optional<FlushSubnormals> flush;  // the float kernel only (lanes.hpp)
  if constexpr (std::is_same_v<T, float>) flush.emplace();
  std::visit(
      [&](const auto& op) {
        using Op = std::decay_t<decltype(op)>;
        // Covered cells: the fluid collision of the bulk, blended with the solid collision.
        auto solid_pass = [&](auto forced_tag) {
          constexpr bool kForced = decltype(forced_tag)::value;
          for (SolidCell& cell : solid_cells_) {
            double f[d2q9::kQ], fluid[d2q9::kQ];
            pull(src, cell.cell, g.stride, f);
            if (cell.interior) {
              interior_collide(f, cell);
              for (int k = 0; k < d2q9::kQ; ++k) dst[k][cell.cell] = static_cast<T>(f[k]);
              continue;
            }
            double drho = 0.0, jx = 0.0, jy = 0.0;
            for (int k = 0; k < d2q9::kQ; ++k) {
              fluid[k] = f[k];
              drho += f[k];
              jx += d2q9::kEx[k] * f[k];
              jy += d2q9::kEy[k] * f[k];
            }
            const double rho = 1.0 + drho;
            const double ux = (jx + (kForced ? 0.5 * fx : 0.0)) / rho,
                         uy = (jy + (kForced ? 0.5 * fy : 0.0)) / rho;
            // A wholly solid cell (weights adding up to 1) gives the fluid collision no share: skip it
            // (docs/model.md §5.1; the result is the same bit for bit).
            double total = 0.0;
            for (int s = 0; s < cell.slots; ++s) total += cell.slot[s].weight;
            if (total != 1.0) op.template collide<kForced>(fluid, fx, fy);
            partially_saturated_collide(f, fluid, rho, ux, uy, cell);
            for (int k = 0; k < d2q9::kQ; ++k) dst[k][cell.cell] = static_cast<T>(f[k]);
          }
        };
        // The bulk (with the solid field where there is one) and the nodes, then the listed cells.
        auto passes = [&](auto forced_tag) {
          constexpr bool kForced = decltype(forced_tag)::value;
          if (solid_field_ != nullptr) {
            stream_collide_rows_field<Op, kForced, T>(src, dst, g, 0, g.ym, op, fx, fy, *solid_field_, nodes);
          } else {
            stream_collide_rows<Op, kForced, T>(src, dst, g, 0, g.ym, op, fx, fy, nodes);
          }
          solid_pass(forced_tag);
        };
        if (forced_) {
          passes(std::true_type{});
        } else {
          passes(std::false_type{});
        }
      },
      params_.collision);
  if (!sponge_.cells.empty()) {
    double feq[d2q9::kQ];
    for (int k = 0; k < d2q9::kQ; ++k)
      feq[k] = d2q9::equilibrium_shifted(k, sponge_.rho, sponge_.ux, sponge_.uy);
    for (const Sponge::Cell& c : sponge_.cells) {
      for (int k = 0; k < d2q9::kQ; ++k)
        dst[k][c.cell] = static_cast<T>(dst[k][c.cell] - c.strength * (dst[k][c.cell] - feq[k]));
    }
  }
  populations.swap();
}

void Fluid::set_solid_cells(std::vector<SolidCell> cells) {
  const LocalGrid& g = grid();
  for (const SolidCell& cell : cells) {
    const std::int64_t j = g.row(cell.cell), i = g.column(cell.cell);
    const std::int32_t type = boundaries_.cell_type(i, j);
    if (type == 2 || type == 3)
      throw std::invalid_argument("Fluid: a cell covered by a solid is a Zou-He node");
  }
  solid_cells_ = std::move(cells);
}

void Fluid::set_solid_field(SolidField* field) {
  if (field != nullptr) {
    const std::size_t n = static_cast<std::size_t>(grid().plane);
    if (field->code.size() != n || field->weight.size() != n)
      throw std::invalid_argument("Fluid: the solid field does not match the lattice");
  }
  solid_field_ = field;
}

bool Fluid::field_covers_node() const {
  if (solid_field_ == nullptr) return false;
  for (const ZouHeNode& node : boundaries_.zou_he_nodes())
    if (solid_field_->code[static_cast<std::size_t>(node.cell)] != SolidField::kNone) return true;
  return false;
}

double Fluid::solid_weight(std::int64_t i, std::int64_t j) const {
  // The field keeps B = 0 outside solids and in listed cells, and 1 in deep interiors.
  return solid_field_ != nullptr ? solid_field_->weight[static_cast<std::size_t>(grid().index(i, j))] : 0.0;
}

Moments Fluid::moments(std::int64_t i, std::int64_t j) const {
  const std::ptrdiff_t c = grid().index(i, j);
  double drho, jx, jy;
  std::visit([&](const auto& p) { sums_at(p.current(), c, drho, jx, jy); }, populations_);
  return moments_of(drho, jx, jy, params_.force_x, params_.force_y);
}

bool Fluid::has_subgrid_model() const {
  const Rr* rr = std::get_if<Rr>(&params_.collision);
  return rr != nullptr && rr->les_factor > 0.0;
}

double Fluid::eddy_viscosity(std::int64_t i, std::int64_t j) const {
  const Rr* rr = std::get_if<Rr>(&params_.collision);
  if (rr == nullptr || rr->les_factor == 0.0) return 0.0;
  const std::ptrdiff_t c = grid().index(i, j);
  double drho = 0.0, mxx = 0.0, myy = 0.0, mxy = 0.0;
  std::visit(
      [&](const auto& populations) {
        const auto& p = populations.current();
        for (int k = 0; k < d2q9::kQ; ++k) {
          const double f = p[k][c];
          drho += f;
          mxx += d2q9::kEx[k] * d2q9::kEx[k] * f;
          myy += d2q9::kEy[k] * d2q9::kEy[k] * f;
          mxy += d2q9::kEx[k] * d2q9::kEy[k] * f;
        }
      },
      populations_);
  const Moments m = moments(i, j);
  // Hermite coefficients of the shifted populations less rho u u (docs/model.md §3.5).
  return rr->eddy_viscosity(m.rho, mxx - drho / 3.0 - m.rho * m.ux * m.ux,
                            myy - drho / 3.0 - m.rho * m.uy * m.uy, mxy - m.rho * m.ux * m.uy);
}

FieldStats Fluid::stats(double speed_limit) const {
  const LocalGrid& g = grid();
  const auto& box = decomposition_.box();
  const double fx = params_.force_x, fy = params_.force_y;
  // A cell near the limit is flagged here and judged by |u| itself below (|u|^2 against limit^2 may round
  // either way).
  const double flag2 = 0.999999 * speed_limit * speed_limit;
  FieldStats s;
  double max_u2 = 0.0;
  // Row by row: rho and |u|^2 of every cell as moments() computes them (a loop the compiler vectorises),
  // then the mass in cell order, so that its sum is the same whatever the loop's form. sqrt is monotone
  // and correctly rounded: the largest |u| is the root of the largest |u|^2.
  std::vector<double> rho(static_cast<std::size_t>(g.xm)), u2(static_cast<std::size_t>(g.xm));
  std::visit(
      [&](const auto& populations) {
        const auto& p = populations.current();
        for (std::int64_t j = 0; j < g.ym; ++j) {
          const std::ptrdiff_t row = g.index(0, j);
          bool bad = false;
          for (std::int64_t i = 0; i < g.xm; ++i) {
            double drho, jx, jy;
            sums_at(p, row + i, drho, jx, jy);
            const Moments m = moments_of(drho, jx, jy, fx, fy);
            const double r = m.rho, q = m.ux * m.ux + m.uy * m.uy;
            rho[static_cast<std::size_t>(i)] = r;
            u2[static_cast<std::size_t>(i)] = q;
            max_u2 = q > max_u2 ? q : max_u2;  // a NaN is never the largest
            bad |= !(r > 0.0) || !(q < flag2) || !std::isfinite(r);
          }
          for (std::int64_t i = 0; i < g.xm; ++i) s.mass_deviation += rho[static_cast<std::size_t>(i)] - 1.0;
          if (!bad || s.bad_cell >= 0) continue;
          for (std::int64_t i = 0; i < g.xm; ++i) {
            const double r = rho[static_cast<std::size_t>(i)],
                         speed = std::sqrt(u2[static_cast<std::size_t>(i)]);
            if (std::isfinite(r) && std::isfinite(speed) && r > 0.0 && !(speed > speed_limit)) continue;
            s.bad_cell = (box.ys + j) * decomposition_.nx() + (box.xs + i);
            s.bad_rho = r;
            s.bad_speed = speed;
            break;
          }
        }
      },
      populations_);
  s.max_speed = std::sqrt(max_u2);
  return s;
}

}  // namespace bplbm::lbm
