#include <iostream>

#include "commands.h"

namespace fogslam_cli {

int RunSimulate(int, char**, int) {
  std::cerr << "fogslam simulate: not built yet\n";
  return 1;
}

}  // namespace fogslam_cli
