// A simple path-following controller (pure pursuit on the reference path,
// proportional speed control), blind to obstacles: the baseline that drives
// the closed loop before any MPC, and a smoke test of the whole chain.
//
//   riskmpc::PathFollower follower;   // default gains
//   follower.Reset(scenario, &error);
//   riskmpc::Input u = follower.Compute(history, &report);
#ifndef RISKMPC_CORE_PATH_FOLLOWER_H_
#define RISKMPC_CORE_PATH_FOLLOWER_H_

#include <memory>
#include <string>
#include <vector>

#include "riskmpc/core/controller.h"
#include "riskmpc/core/reference_path.h"

namespace riskmpc {

class PathFollower final : public Controller {
 public:
  struct Options {
    double lookahead_base = 3.0;  // pure-pursuit lookahead at rest [m]
    double lookahead_gain = 0.8;  // extra lookahead per m/s [s]
    double speed_gain = 1.0;      // acceleration per m/s of speed error [1/s]
    double wheelbase = 4.611;     // the nominal model's L [m]
    InputLimits limits;
    bool IsValid(std::string* error) const;
  };
  PathFollower() = default;
  explicit PathFollower(Options options) : options_(options) {}
  std::string name() const override { return "path_follower"; }
  bool Reset(const Scenario& scenario, std::string* error) override;
  Input Compute(const std::vector<Observation>& history,
                StageReport* report) override;

 private:
  Options options_;
  std::unique_ptr<ReferencePath> reference_;
};

}  // namespace riskmpc

#endif  // RISKMPC_CORE_PATH_FOLLOWER_H_
