#include "riskmpc/propagation/loss_samples.h"

#include <cmath>

namespace riskmpc {

double LossSamples::Mean() const { return mean_weights.dot(values); }

double LossSamples::Variance() const {
  const double mu = Mean();
  return cov_weights.dot((values.array() - mu).square().matrix());
}

bool LossSamples::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = "LossSamples: " + m;
    return false;
  };
  if (values.size() == 0) return fail("no samples");
  if (mean_weights.size() != values.size() ||
      cov_weights.size() != values.size()) {
    return fail("weights have " + std::to_string(mean_weights.size()) +
                " and " + std::to_string(cov_weights.size()) + " entries for " +
                std::to_string(values.size()) + " samples");
  }
  if (center < 0 || center >= values.size()) {
    return fail("center index " + std::to_string(center) + " out of range");
  }
  if (!values.allFinite() || !mean_weights.allFinite() ||
      !cov_weights.allFinite()) {
    return fail("non-finite value or weight");
  }
  return true;
}

}  // namespace riskmpc
