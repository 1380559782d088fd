# robot.launch: loaded into the robot_tier node's private namespace. Keys: see
# packages/fogslam_ros/include/fogslam_ros/params.h (node options), tier/ (TierConfig,
# fogslam_tiers/tier_config.h), filter/ (or an .ini in tier/filter_config).
odom_source: tf          # odom -> base_link from tf; topic: nav_msgs/Odometry on odom
map_frame: map
odom_frame: odom
base_frame: base_link
tf_wait_s: 0.2
map_publish_period_s: 5.0
transform_publish_period_s: 0.05
save_map_stem: fogslam_robot_map
end_after_idle_s: 0.0    # 0: the run lasts as long as the node; > 0: ends after that much silence
tier:
  worker_id: robot
  edge_id: edge
  heartbeat_period_s: 0.1
  loss_timeout_s: 0.5
