# all_tiers.launch: one host. Keys as in packages/fogslam_ros/include/fogslam_ros/params.h
# (node options at the top, the tier under tier/, the filter under filter/ or an .ini in
# tier/filter_config); the launch file sets the ones every tier must agree on.
robot_tier:
  odom_source: tf               # odom -> base_link from tf (topic: nav_msgs/Odometry on odom)
  map_publish_period_s: 5.0
  end_after_idle_s: 3.0         # a bag's run ends 3 s after its last scan
  tier:
    worker_id: robot
    edge_id: edge
edge_tier:
  publish_tf: false             # the robot broadcasts the same map -> odom
  map_publish_period_s: 5.0
  tier:
    worker_id: edge
    edge_id: edge
    workers: [robot, cloud-1]
    join_wait_s: 10.0
cloud_tier:
  tier:
    worker_id: cloud-1
    edge_id: edge
