#include <iostream>

#include "commands.h"

namespace fogslam_cli {

int RunInspect(int, char**, int) {
  std::cerr << "fogslam inspect: not built yet\n";
  return 1;
}

}  // namespace fogslam_cli
