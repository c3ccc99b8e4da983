// The ablation runner's command line: see ablation_runner.h and
// docs/ablation.md.
//
//   build/bench/ablation --methods=vanilla-mpc,dr-ut-mpc --seeds=5 --jobs=2
#include <iostream>
#include <string>
#include <vector>

#include "ablation_runner.h"

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  return riskmpc::AblationMain(args, std::cout, std::cerr);
}
