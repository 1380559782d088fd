# cloud.launch: loaded into the cloud_tier node's private namespace (see robot.yaml).
tier:
  edge_id: edge
  heartbeat_period_s: 0.1
