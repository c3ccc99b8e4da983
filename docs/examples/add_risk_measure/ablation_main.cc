// Tutorial 1, the ablation: the library's ablation runner with the new
// measure linked in (gaussian_entropic.cc registers it), so that
// "ut/gaussian_entropic/ceres_al" is a method like any other.
//
//   docs_ablation_gaussian_entropic --seeds=5
//       --methods=cvar-mpc,ut/gaussian_entropic/ceres_al
#include <iostream>
#include <string>
#include <vector>

#include "ablation_runner.h"

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  return riskmpc::AblationMain(args, std::cout, std::cerr);
}
