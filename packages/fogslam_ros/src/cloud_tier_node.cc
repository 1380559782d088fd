// rosrun fogslam_ros cloud_tier_node: the cloud tier as a standalone node (TierNode).
#include "fogslam_ros/tier_node.h"

int main(int argc, char** argv) { return fogslam_ros::TierNodeMain(argc, argv, "cloud"); }
