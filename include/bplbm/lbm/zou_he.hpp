// A Zou–He node (Zou & He 1997) of an open boundary segment and its reconstruction: what the bulk kernels
// need of boundary.hpp (no MPI, no allocation).
#pragma once

#include <cstddef>

namespace bplbm::lbm {

enum class Side { kLeft = 0, kRight = 1, kBottom = 2, kTop = 3 };

/// A Zou–He node: an owned cell on an open segment with the density and velocity it must carry.
struct ZouHeNode {
  std::ptrdiff_t cell;  // plane offset
  Side side;
  bool given_density;  // pressure node (else velocity node)
  bool equilibrium;    // pressure node set to f^eq(density, u_n n) instead of a Zou-He reconstruction
  double density;      // for pressure nodes
  double ux, uy;       // for velocity nodes (lattice)
};

/// Reconstructs the unknown populations of a Zou–He node in f (pre-collision) in place. An equilibrium
/// node: f becomes the equilibrium of its density and the Zou-He normal velocity (returns true: the caller
/// does not collide it).
bool reconstruct_zou_he(const ZouHeNode& node, double* f);

}  // namespace bplbm::lbm
