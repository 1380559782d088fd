#include <iostream>

#include "commands.h"

namespace fogslam_cli {

int RunSlam(int, char**, int) {
  std::cerr << "fogslam slam: not built yet\n";
  return 1;
}

}  // namespace fogslam_cli
