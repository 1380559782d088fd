# edge.launch: loaded into the edge_tier node's private namespace (see robot.yaml).
map_frame: map
odom_frame: odom
base_frame: base_link
map_publish_period_s: 5.0
publish_tf: true
save_map_stem: fogslam_edge_map
tier:
  worker_id: edge
  edge_id: edge
  workers: [robot, cloud-1]     # every worker id the edge expects
  cloud_workers: [cloud-1]      # the ones on cloud_url, when the edge bridges two buses
  join_wait_s: 10.0
  robot_edge_mbps: 100.0
  edge_cloud_mbps: 15.0
  broker_deadline_s: 1.0         # Tres: the broker's deadline and the miss count's
# The broker policy's own options, under its lookup name (costmap's convention).
fogslam_offload/Ilp:
  node_limit: 1000000
