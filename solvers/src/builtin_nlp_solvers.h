// Internal: factories of the built-in solver plugins, registered by
// RegisterBuiltins() in nlp_solver.cc.
#ifndef RISKMPC_SOLVERS_SRC_BUILTIN_NLP_SOLVERS_H_
#define RISKMPC_SOLVERS_SRC_BUILTIN_NLP_SOLVERS_H_

#include <memory>

#include "riskmpc/solvers/nlp_solver.h"

namespace riskmpc {
namespace internal {

std::unique_ptr<NlpSolver> NewCeresPenaltySolver(
    const NlpSolverOptions& options);
std::unique_ptr<NlpSolver> NewCeresAlSolver(const NlpSolverOptions& options);
std::unique_ptr<NlpSolver> NewSqpSolver(const NlpSolverOptions& options);
#ifdef RISKMPC_WITH_IPOPT
std::unique_ptr<NlpSolver> NewIpoptSolver(const NlpSolverOptions& options);
#endif

}  // namespace internal
}  // namespace riskmpc

#endif  // RISKMPC_SOLVERS_SRC_BUILTIN_NLP_SOLVERS_H_
