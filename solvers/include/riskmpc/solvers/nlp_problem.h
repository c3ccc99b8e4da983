// The problem every solver plugin consumes:
//
//   min_z  1/2 ||r(z)||^2   s.t.  c(z) <= 0,   lower <= z <= upper.
//
// The MPC transcription (mpc_problem.h) implements it once; Ceres with a
// penalty, Ceres inside an augmented-Lagrangian loop and IPOPT all solve the
// same instance, which is what makes a comparison between them fair.
//
//   class MyProblem : public riskmpc::NlpProblem { ... };
//   MyProblem problem;
//   std::string error;
//   auto solver = riskmpc::CreateNlpSolver("ipopt",
//   riskmpc::NlpSolverOptions(),
//                                          &error);
//   std::vector<double> z(problem.NumVariables(), 0.0);
//   riskmpc::SolverSummary summary = solver->Solve(problem, z.data(), nullptr);
//   std::cout << summary.BriefReport() << "\n";
#ifndef RISKMPC_SOLVERS_NLP_PROBLEM_H_
#define RISKMPC_SOLVERS_NLP_PROBLEM_H_

namespace riskmpc {

class NlpProblem {
 public:
  virtual ~NlpProblem() = default;
  virtual int NumVariables() const = 0;
  virtual int NumResiduals() const = 0;
  virtual int NumConstraints() const = 0;
  // Box bounds on z (use +-infinity for none).
  virtual void Bounds(double* lower, double* upper) const = 0;
  // Any output pointer may be null. residual_jacobian is NumResiduals() x
  // NumVariables() and constraint_jacobian is NumConstraints() x
  // NumVariables(), both row-major. Returns false when z cannot be evaluated.
  virtual bool Evaluate(const double* z, double* residuals,
                        double* residual_jacobian, double* constraints,
                        double* constraint_jacobian) const = 0;
};

}  // namespace riskmpc

#endif  // RISKMPC_SOLVERS_NLP_PROBLEM_H_
