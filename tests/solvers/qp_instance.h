// What the tests of the sqp solver's two QPs share: a QP as the test data
// stores it (tests/data/sqp_*.txt: a line "n m w", then one entry per line,
// "H i j v" (lower triangle), "A i j v", "g i v", "b i v" and "box i lo
// hi"; lines starting with # are comments), and random positive definite
// Hessians.
#ifndef RISKMPC_TESTS_SOLVERS_QP_INSTANCE_H_
#define RISKMPC_TESTS_SOLVERS_QP_INSTANCE_H_

#include <Eigen/Core>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "nlp_evaluator.h"

namespace riskmpc {
namespace internal {

struct QpInstance {
  Eigen::MatrixXd H;
  Eigen::VectorXd g, b, lo, hi;
  RowMajorMatrix A;
  double w = 0.0;  // the elastic weight
};

// B B^T + 0.1 I with B uniform in [-1, 1]^(n x n), from std::srand(seed).
inline Eigen::MatrixXd RandomSpd(int n, unsigned seed) {
  std::srand(seed);
  const Eigen::MatrixXd B = Eigen::MatrixXd::Random(n, n);
  return B * B.transpose() + 0.1 * Eigen::MatrixXd::Identity(n, n);
}

inline bool LoadQp(const std::string& path, QpInstance* qp) {
  std::ifstream in(path);
  std::string line;
  int n = -1, m = -1;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    if (n < 0) {
      s >> n >> m >> qp->w;
      qp->H = Eigen::MatrixXd::Zero(n, n);
      qp->A = RowMajorMatrix::Zero(m, n);
      qp->g.resize(n);
      qp->b.resize(m);
      qp->lo.resize(n);
      qp->hi.resize(n);
      continue;
    }
    std::string tag;
    int i = 0, j = 0;
    s >> tag >> i;
    if (tag == "H") {
      s >> j >> qp->H(i, j);
      qp->H(j, i) = qp->H(i, j);
    } else if (tag == "A") {
      s >> j >> qp->A(i, j);
    } else if (tag == "g") {
      s >> qp->g[i];
    } else if (tag == "b") {
      s >> qp->b[i];
    } else if (tag == "box") {
      s >> qp->lo[i] >> qp->hi[i];
    }
  }
  return n > 0;
}

}  // namespace internal
}  // namespace riskmpc

#endif  // RISKMPC_TESTS_SOLVERS_QP_INSTANCE_H_
