// Helpers shared by the learning tests: reference data and finite
// differences.
#ifndef RISKMPC_TESTS_LEARNING_TEST_UTIL_H_
#define RISKMPC_TESTS_LEARNING_TEST_UTIL_H_

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "riskmpc/core/types.h"

namespace riskmpc {
namespace testing {

inline nlohmann::json LoadReference() {
  std::ifstream in(std::string(RISKMPC_TEST_DATA_DIR) + "/gp_reference.json");
  return nlohmann::json::parse(in);
}

inline Matrix ToMatrix(const nlohmann::json& rows) {
  Matrix m(rows.size(), rows[0].size());
  for (size_t r = 0; r < rows.size(); ++r) {
    for (size_t c = 0; c < rows[r].size(); ++c) m(r, c) = rows[r][c];
  }
  return m;
}

inline Vector ToVector(const nlohmann::json& v) {
  Vector out(v.size());
  for (size_t i = 0; i < v.size(); ++i) out(i) = v[i];
  return out;
}

// |a - b| <= tol * max(1, |b|): relative, absolute near zero.
inline bool Close(double a, double b, double tol) {
  return std::abs(a - b) <= tol * std::max(1.0, std::abs(b));
}

// Central-difference Jacobian (rows x cols, row-major) of f: R^cols -> R^rows.
inline std::vector<double> CentralDifference(
    const std::function<void(const double*, double*)>& f, const double* x,
    int rows, int cols, double h = 1e-6) {
  std::vector<double> jac(rows * cols), xp(x, x + cols), fp(rows), fm(rows);
  for (int c = 0; c < cols; ++c) {
    xp[c] = x[c] + h;
    f(xp.data(), fp.data());
    xp[c] = x[c] - h;
    f(xp.data(), fm.data());
    xp[c] = x[c];
    for (int r = 0; r < rows; ++r)
      jac[r * cols + c] = (fp[r] - fm[r]) / (2 * h);
  }
  return jac;
}

// Smooth test data: M points in [-2, 2]^d and p outputs.
inline void SmoothData(int m, int d, int p, unsigned seed, Matrix* x,
                       Matrix* y) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  std::normal_distribution<double> noise(0.0, 0.05);
  x->resize(m, d);
  y->resize(m, p);
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < d; ++j) (*x)(i, j) = u(rng);
    for (int o = 0; o < p; ++o) {
      double s = 0.3 * o;
      for (int j = 0; j < d; ++j)
        s += std::sin((1.0 + 0.2 * o) * (*x)(i, j) + j);
      (*y)(i, o) = s + noise(rng);
    }
  }
}

}  // namespace testing
}  // namespace riskmpc

#endif  // RISKMPC_TESTS_LEARNING_TEST_UTIL_H_
