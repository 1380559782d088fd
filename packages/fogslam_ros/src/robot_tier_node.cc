// rosrun fogslam_ros robot_tier_node: the robot tier as a standalone node (TierNode).
#include "fogslam_ros/tier_node.h"

int main(int argc, char** argv) { return fogslam_ros::TierNodeMain(argc, argv, "robot"); }
