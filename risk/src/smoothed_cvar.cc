#include "riskmpc/risk/smoothed_cvar.h"

#include <algorithm>
#include <utility>
#include <vector>

namespace riskmpc {
namespace {

// p_h(x) and its derivative, the ramp clamp(x / h + 1/2, 0, 1).
inline double SmoothPlus(double x, double h) {
  if (x <= -0.5 * h) return 0.0;
  if (x >= 0.5 * h) return x;
  const double t = x + 0.5 * h;
  return t * t / (2.0 * h);
}
inline double Ramp(double x, double h) {
  return std::min(1.0, std::max(0.0, x / h + 0.5));
}

}  // namespace

double SmoothedEmpiricalCvar(const LossSamples& samples, double epsilon,
                             double h, Eigen::VectorXd* gradient) {
  const int n = samples.size();
  const double* values = samples.values.data();
  const double* wm = samples.mean_weights.data();

  double positive_mass = 0.0;
  for (int i = 0; i < n; ++i) positive_mass += std::max(wm[i], 0.0);
  // Weights summing to one always have positive mass; a set without any is
  // treated as uniform rather than divided by zero.
  const bool uniform = !(positive_mass > 0.0);
  const double scale = uniform ? 1.0 / n : 1.0 / positive_mass;
  auto weight = [&](int i) {
    return uniform ? scale : std::max(wm[i], 0.0) * scale;
  };

  // (value, mass) sorted by value; per-thread scratch so that Evaluate does
  // not allocate once it has seen the largest sample count.
  thread_local std::vector<std::pair<double, double>> atoms;
  atoms.resize(n);
  for (int i = 0; i < n; ++i) atoms[i] = {values[i], weight(i)};
  std::sort(atoms.begin(), atoms.end());

  // G(z) = sum_i w_i Ramp(L_i - z) decreases from 1 to 0; the minimiser z*
  // solves G(z*) = tau. Sweep z downwards over the breakpoints L_i + h/2
  // (atom i starts to ramp) and L_i - h/2 (atom i is fully counted); G is
  // affine between consecutive breakpoints.
  const double tau = 1.0 - epsilon;
  const double half = 0.5 * h;
  int next_active = n - 1;  // next atom whose ramp starts
  int next_full = n - 1;    // next atom whose ramp ends
  double full_mass = 0.0, active_mass = 0.0, active_moment = 0.0;
  double z_current = atoms[n - 1].first + half;
  auto g_at = [&](double z) {
    return full_mass + 0.5 * active_mass +
           (active_moment - z * active_mass) / h;
  };
  double z_star = atoms[0].first - half;
  while (next_full >= 0) {
    const bool activate = next_active >= 0 && atoms[next_active].first + half >=
                                                  atoms[next_full].first - half;
    const double z_next = activate ? atoms[next_active].first + half
                                   : atoms[next_full].first - half;
    if (g_at(z_next) >= tau) {
      if (active_mass > 0.0) {
        const double z =
            (active_moment + h * (full_mass + 0.5 * active_mass - tau)) /
            active_mass;
        z_star = std::min(z_current, std::max(z_next, z));
      } else {
        z_star = z_current;
      }
      break;
    }
    if (activate) {
      const auto& a = atoms[next_active--];
      active_mass += a.second;
      active_moment += a.second * a.first;
    } else {
      const auto& a = atoms[next_full--];
      active_mass -= a.second;
      active_moment -= a.second * a.first;
      full_mass += a.second;
    }
    z_current = z_next;
  }

  // Value and gradient straight from the samples at z*, so that rounding
  // in the sweep's running sums does not reach them.
  const double inv_tail = 1.0 / tau;
  double sum = 0.0;
  for (int i = 0; i < n; ++i)
    sum += weight(i) * SmoothPlus(values[i] - z_star, h);
  if (gradient != nullptr) {
    if (gradient->size() != n) gradient->resize(n);
    for (int i = 0; i < n; ++i) {
      (*gradient)[i] = weight(i) * Ramp(values[i] - z_star, h) * inv_tail;
    }
  }
  return z_star + sum * inv_tail;
}

}  // namespace riskmpc
