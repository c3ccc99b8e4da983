// The exact GP's batch prediction for a chunk of kBatchLanes inputs, one
// input per vector lane: kernel rows, the mean's dot products and the
// forward substitution L v = k*. Internal to learning/.
//
// Why lanes over inputs: Eigen's blocked triangular solve with 13
// right-hand sides spent half its time packing operands. Here each row of L
// is a scalar broadcast against all inputs at once, and the substitution's
// partial sums stay in registers. Where the CPU has AVX-512 (checked at run
// time), the chunk runs on eight-lane vectors; otherwise on four. Its values
// agree with Predict's to a few ulp, not bit for bit: its exponentials use
// tables (of sixteen on eight lanes, of four on four lanes with AVX2) and
// lower degrees than the kernel vector's, and its distances are fused.
//
//   internal::BatchChunkArgs args = ...;  // one GP block
//   internal::PredictChunk(args, qz, kr, mean_sum, sum_sq, BestBatchIsa(),
//                          lanes);
#ifndef RISKMPC_LEARNING_SRC_BATCH_INTERNAL_H_
#define RISKMPC_LEARNING_SRC_BATCH_INTERNAL_H_

#include <Eigen/Core>

namespace riskmpc {
namespace internal {

constexpr int kBatchLanes = 16;

struct BatchChunkArgs {
  int n = 0;                       // training points
  int d = 0;                       // input dimension
  double sf2 = 0.0;                // signal variance
  const double* points = nullptr;  // n x d (scaled), leading dimension pld
  Eigen::Index pld = 0;
  const double* factor = nullptr;  // mirrored Cholesky factor, ld
  Eigen::Index ld = 0;
  const double* inv_diag = nullptr;  // 1 / L_ii
  const double* alpha = nullptr;     // n x num_alpha, leading dimension ald
  Eigen::Index ald = 0;
  int num_alpha = 0;  // 0: no mean
  bool variance = true;
};

enum class BatchIsa { kFourLanes, kEightLanes };
// kEightLanes where the running CPU and compiler support AVX-512F.
BatchIsa BestBatchIsa();
bool BatchIsaAvailable(BatchIsa isa);

// qz: d x kBatchLanes scaled inputs (input c in column c of each row j, at
// qz[j * kBatchLanes + c]). kr: n x kBatchLanes scratch. Writes
// mean_sum[a * kBatchLanes + c] = sum_i alpha(i, a) k*_i(c) for
// a < num_alpha and, if args.variance, sum_sq[c] = ||L^-1 k*(c)||^2, for
// the inputs c < lanes (at least those: the tail of a batch runs on fewer
// vectors). isa must be available.
void PredictChunk(const BatchChunkArgs& args, const double* qz, double* kr,
                  double* mean_sum, double* sum_sq, BatchIsa isa,
                  int lanes = kBatchLanes);

}  // namespace internal
}  // namespace riskmpc

#endif  // RISKMPC_LEARNING_SRC_BATCH_INTERNAL_H_
