#include "bplbm/lbm/boundary.hpp"

#include <algorithm>
#include <stdexcept>

#include "bplbm/core/error.hpp"
#include "bplbm/core/log.hpp"
#include "bplbm/lbm/d2q9.hpp"

namespace bplbm::lbm {
namespace {

struct Frame {
  int nx, ny;  // inward normal
  int tx, ty;  // tangent: the normal turned by +90 degrees
};

Frame frame(Side side) {
  switch (side) {
    case Side::kLeft:
      return {1, 0, 0, 1};
    case Side::kRight:
      return {-1, 0, 0, -1};
    case Side::kBottom:
      return {0, 1, -1, 0};
    case Side::kTop:
      return {0, -1, 1, 0};
  }
  return {1, 0, 0, 1};
}

bool is_zou_he(SideType t) {
  return t == SideType::kPressure || t == SideType::kVelocity || t == SideType::kParabolic;
}
bool is_open(SideType t) { return is_zou_he(t) || t == SideType::kOutflow; }

std::int64_t wrap(std::int64_t v, std::int64_t n) { return ((v % n) + n) % n; }

}  // namespace

const char* side_name(Side side) {
  switch (side) {
    case Side::kLeft:
      return "left";
    case Side::kRight:
      return "right";
    case Side::kBottom:
      return "bottom";
    case Side::kTop:
      return "top";
  }
  return "?";
}

const char* side_type_name(SideType type) { return core::name_of(kSideTypes, type); }

std::string cell_type_legend() {
  std::string legend;
  for (const auto& row : kCellTypes) {
    if (!legend.empty()) legend += ", ";
    legend += std::to_string(static_cast<std::int32_t>(row.value)) + " " + row.help;
  }
  return legend;
}

BoundaryConditions::BoundaryConditions(const parallel::Decomposition& dec, const LocalGrid& g,
                                       const SideSpecs& sides) {
  using core::InputError;
  const std::int64_t nx = dec.nx(), ny = dec.ny();
  const auto& box = dec.box();
  xm_ = g.xm;
  cell_types_.assign(static_cast<std::size_t>(g.xm * g.ym), static_cast<std::int32_t>(CellType::kFluid));

  auto spec = [&](Side s) -> const SideSpec& { return sides[static_cast<int>(s)]; };
  const bool px = spec(Side::kLeft).type == SideType::kPeriodic;
  const bool py = spec(Side::kBottom).type == SideType::kPeriodic;
  if (px != (spec(Side::kRight).type == SideType::kPeriodic) ||
      py != (spec(Side::kTop).type == SideType::kPeriodic)) {
    throw std::logic_error(
        "boundary: a periodic side needs its opposite side periodic too (checked by the scene)");
  }
  if (px != dec.periodic_x() || py != dec.periodic_y()) {
    throw core::Error(core::ExitCode::kOther,
                      "boundary: decomposition periodicity differs from the boundary sides");
  }
  for (int s = 0; s < 4; ++s) {
    const SideSpec& sp = sides[s];
    if (!is_open(sp.type)) continue;
    const std::int64_t length = s < 2 ? ny : nx;
    if (sp.segment_begin < 0 || sp.segment_end > length || sp.segment_begin >= sp.segment_end) {
      throw InputError(core::format(
          "boundary.%s: the open segment covers no cell of the side (cells %lld to %lld of %lld)",
          side_name(static_cast<Side>(s)), static_cast<long long>(sp.segment_begin),
          static_cast<long long>(sp.segment_end), static_cast<long long>(length)));
    }
  }
  // Open segments on two sides must not share a corner cell: the corner node would get two prescriptions.
  auto open_at = [&](Side s, std::int64_t t) {
    const SideSpec& sp = spec(s);
    return is_open(sp.type) && t >= sp.segment_begin && t < sp.segment_end;
  };
  for (Side a : {Side::kLeft, Side::kRight}) {
    for (Side b : {Side::kBottom, Side::kTop}) {
      const std::int64_t ta = b == Side::kBottom ? 0 : ny - 1;
      const std::int64_t tb = a == Side::kLeft ? 0 : nx - 1;
      if (open_at(a, ta) && open_at(b, tb)) {
        throw InputError(
            core::format("boundary: the open segments of the %s and %s sides meet in a corner; "
                         "shorten one of them by a cell",
                         side_name(a), side_name(b)));
      }
    }
  }

  for (std::int64_t j = 0; j < g.ym; ++j) {
    for (std::int64_t i = 0; i < g.xm; ++i) {
      const std::int64_t gi = box.xs + i, gj = box.ys + j;
      const std::ptrdiff_t receiver = g.index(i, j);
      CellType type = CellType::kFluid;
      for (int k = 1; k < d2q9::kQ; ++k) {
        const std::int64_t si = gi - d2q9::kEx[k], sj = gj - d2q9::kEy[k];
        const bool out_x = !px && (si < 0 || si >= nx);
        const bool out_y = !py && (sj < 0 || sj >= ny);
        if (!out_x && !out_y) continue;
        const std::ptrdiff_t ghost = g.index(si - box.xs, sj - box.ys);
        bool outflow = false;
        if (out_x != out_y) {
          const Side side =
              out_x ? (si < 0 ? Side::kLeft : Side::kRight) : (sj < 0 ? Side::kBottom : Side::kTop);
          const std::int64_t t = out_x ? wrap(sj, ny) : wrap(si, nx);
          outflow = spec(side).type == SideType::kOutflow && open_at(side, t);
          if (outflow) {
            const Frame f = frame(side);
            copies_.push_back({k, ghost, k, g.index(si - box.xs + f.nx, sj - box.ys + f.ny)});
            type = CellType::kOutflow;
          }
        }
        if (!outflow) {
          // Half-way bounce-back: what left the receiver towards the wall comes back reversed.
          copies_.push_back({k, ghost, d2q9::kOpposite[k], receiver});
          if (type == CellType::kFluid) type = CellType::kNextToWall;
        }
      }
      // Zou–He nodes.
      for (int s = 0; s < 4; ++s) {
        const Side side = static_cast<Side>(s);
        const SideSpec& sp = sides[s];
        if (!is_zou_he(sp.type)) continue;
        const bool on_side = (side == Side::kLeft && gi == 0) || (side == Side::kRight && gi == nx - 1) ||
                             (side == Side::kBottom && gj == 0) || (side == Side::kTop && gj == ny - 1);
        const std::int64_t t = s < 2 ? gj : gi;
        if (!on_side || !open_at(side, t)) continue;
        ZouHeNode node{receiver,       side,       sp.type == SideType::kPressure,
                       sp.equilibrium, sp.density, sp.velocity_x,
                       sp.velocity_y};
        if (sp.type == SideType::kParabolic) {
          const double length = static_cast<double>(sp.segment_end - sp.segment_begin);
          const double pos = static_cast<double>(t - sp.segment_begin) + 0.5;
          const double un = sp.velocity_max * 4.0 * pos * (length - pos) / (length * length);
          const Frame f = frame(side);
          node.ux = un * f.nx;
          node.uy = un * f.ny;
        }
        nodes_.push_back(node);
        node_velocity_.push_back({node.ux, node.uy});
        type = node.given_density ? CellType::kPressureNode : CellType::kVelocityNode;
      }
      cell_types_[static_cast<std::size_t>(j * g.xm + i)] = static_cast<std::int32_t>(type);
    }
  }
  // The kernels take the nodes in one pass over the rows (NodeCursor): they must be in cell order.
  if (!std::is_sorted(nodes_.begin(), nodes_.end(),
                      [](const ZouHeNode& a, const ZouHeNode& b) { return a.cell < b.cell; }))
    throw std::logic_error("boundary: the Zou-He nodes are not in cell order");
}

void BoundaryConditions::set_velocity_scale(double scale) {
  for (std::size_t k = 0; k < nodes_.size(); ++k) {
    nodes_[k].ux = scale * node_velocity_[k][0];
    nodes_[k].uy = scale * node_velocity_[k][1];
  }
}

void BoundaryConditions::set_side_density(Side side, double density) {
  for (ZouHeNode& node : nodes_)
    if (node.side == side && node.given_density) node.density = density;
}

std::int32_t BoundaryConditions::cell_type(std::int64_t i, std::int64_t j) const {
  return cell_types_[static_cast<std::size_t>(j * xm_ + i)];
}

bool reconstruct_zou_he(const ZouHeNode& node, double* f) {
  const Frame fr = frame(node.side);
  const int n = d2q9::direction(fr.nx, fr.ny), mn = d2q9::kOpposite[n];
  const int t = d2q9::direction(fr.tx, fr.ty), mt = d2q9::kOpposite[t];
  const int n_plus_t = d2q9::direction(fr.nx + fr.tx, fr.ny + fr.ty), mn_mt = d2q9::kOpposite[n_plus_t];
  const int n_minus_t = d2q9::direction(fr.nx - fr.tx, fr.ny - fr.ty), mn_pt = d2q9::kOpposite[n_minus_t];
  // Populations are stored as f - w; the weights of the known ones add up to 1 in rho (1 - u_n) = ...
  const double tangential = f[0] + f[t] + f[mt];
  const double outgoing = f[mn] + f[mn_mt] + f[mn_pt];
  const double known = 1.0 + tangential + 2.0 * outgoing;
  double rho, un, ut;
  if (node.given_density) {
    rho = node.density;
    un = 1.0 - known / rho;
    ut = 0.0;
  } else {
    un = node.ux * fr.nx + node.uy * fr.ny;
    ut = node.ux * fr.tx + node.uy * fr.ty;
    rho = known / (1.0 - un);
  }
  if (node.equilibrium && node.given_density) {
    const double ux = un * fr.nx, uy = un * fr.ny;
    for (int k = 0; k < d2q9::kQ; ++k) f[k] = d2q9::equilibrium_shifted(k, rho, ux, uy);
    return true;
  }
  const double half_diff = 0.5 * (f[t] - f[mt]);
  f[n] = f[mn] + (2.0 / 3.0) * rho * un;
  f[n_plus_t] = f[mn_mt] - half_diff + rho * un / 6.0 + 0.5 * rho * ut;
  f[n_minus_t] = f[mn_pt] + half_diff + rho * un / 6.0 - 0.5 * rho * ut;
  return false;
}

}  // namespace bplbm::lbm
