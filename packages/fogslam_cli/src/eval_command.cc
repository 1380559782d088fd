#include <iostream>

#include "commands.h"

namespace fogslam_cli {

int RunEval(int, char**, int) {
  std::cerr << "fogslam eval: not built yet\n";
  return 1;
}

}  // namespace fogslam_cli
