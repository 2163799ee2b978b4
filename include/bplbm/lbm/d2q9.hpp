// The D2Q9 velocity set (Qian, d'Humières & Lallemand 1992). Kernel header: no MPI, no allocation.
//
//   6 2 5     index: 0 rest, 1 E, 2 N, 3 W, 4 S, 5 NE, 6 NW, 7 SW, 8 SE
//   3 0 1
//   7 4 8
#pragma once

namespace bplbm::lbm::d2q9 {

inline constexpr int kQ = 9;
inline constexpr int kEx[kQ] = {0, 1, 0, -1, 0, 1, -1, -1, 1};
inline constexpr int kEy[kQ] = {0, 0, 1, 0, -1, 1, 1, -1, -1};
inline constexpr int kOpposite[kQ] = {0, 3, 4, 1, 2, 7, 8, 5, 6};
inline constexpr double kW0 = 4.0 / 9.0, kW1 = 1.0 / 9.0, kW2 = 1.0 / 36.0;
inline constexpr double kWeight[kQ] = {kW0, kW1, kW1, kW1, kW1, kW2, kW2, kW2, kW2};
inline constexpr double kCs2 = 1.0 / 3.0;

/// Index of the direction with velocity (ex, ey).
inline constexpr int direction(int ex, int ey) {
  for (int k = 0; k < kQ; ++k) {
    if (kEx[k] == ex && kEy[k] == ey) return k;
  }
  return -1;
}

/// Second-order equilibrium f_k^eq(rho, u) = w_k rho (1 + 3 e.u + 9/2 (e.u)^2 - 3/2 u^2).
inline double equilibrium(int k, double rho, double ux, double uy) {
  const double eu = kEx[k] * ux + kEy[k] * uy;
  return kWeight[k] * rho * (1.0 + 3.0 * eu + 4.5 * eu * eu - 1.5 * (ux * ux + uy * uy));
}

/// The same, shifted by the weight as stored: f_k^eq - w_k = w_k ((rho - 1) + rho (3 e.u + ...)).
inline double equilibrium_shifted(int k, double rho, double ux, double uy) {
  const double eu = kEx[k] * ux + kEy[k] * uy;
  return kWeight[k] * ((rho - 1.0) + rho * (3.0 * eu + 4.5 * eu * eu - 1.5 * (ux * ux + uy * uy)));
}

}  // namespace bplbm::lbm::d2q9
