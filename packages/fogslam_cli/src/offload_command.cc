#include <iostream>

#include "commands.h"

namespace fogslam_cli {

int RunOffload(int, char**, int) {
  std::cerr << "fogslam offload: not built yet\n";
  return 1;
}

}  // namespace fogslam_cli
