#include "riskmpc/risk/normal_distribution.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace riskmpc {

double NormalPdf(double x) {
  constexpr double kInvSqrt2Pi = 0.398942280401432677939946059934;
  return kInvSqrt2Pi * std::exp(-0.5 * x * x);
}

double NormalCdf(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

double NormalQuantile(double p) {
  if (!(p > 0.0 && p < 1.0)) return std::numeric_limits<double>::quiet_NaN();
  if (p == 0.5) return 0.0;
  // Solve in the smaller tail so that the target keeps its relative
  // precision: Phi^-1(p) = -Phi^-1(1 - p).
  const bool upper = p > 0.5;
  const double tail = upper ? 1.0 - p : p;  // find x <= 0 with Phi(x) = tail
  double lo = -40.0, hi = 0.0;
  for (int i = 0; i < 200 && hi - lo > 1e-15; ++i) {
    const double mid = 0.5 * (lo + hi);
    (NormalCdf(mid) < tail ? lo : hi) = mid;
  }
  double x = 0.5 * (lo + hi);
  // Newton polish in log space, well conditioned far in the tail.
  for (int i = 0; i < 3; ++i) {
    const double cdf = NormalCdf(x);
    if (cdf <= 0.0) break;
    x -= (std::log(cdf) - std::log(tail)) * cdf / NormalPdf(x);
  }
  x = std::min(x, 0.0);  // the smaller tail lies left of 0
  return upper ? -x : x;
}

}  // namespace riskmpc
