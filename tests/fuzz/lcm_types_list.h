#ifndef FOGSLAM_TESTS_FUZZ_LCM_TYPES_LIST_H_
#define FOGSLAM_TESTS_FUZZ_LCM_TYPES_LIST_H_

#include "fogslam/ack_t.hpp"
#include "fogslam/broker_decision_t.hpp"
#include "fogslam/control_t.hpp"
#include "fogslam/heartbeat_t.hpp"
#include "fogslam/link_stats_t.hpp"
#include "fogslam/location_update_t.hpp"
#include "fogslam/particle_assignment_t.hpp"
#include "fogslam/particle_migration_t.hpp"
#include "fogslam/resampling_plan_t.hpp"
#include "fogslam/scan_t.hpp"
#include "fogslam/step_result_t.hpp"
#include "fogslam/tier_stats_t.hpp"
#include "fogslam/tile_request_t.hpp"

// Every fogslam LCM message type (the types a bus carries; particle_result_t and tile_t
// travel inside step_result_t and particle_migration_t), in the order the secure_lcm
// harness numbers them (byte 0 of its inputs): X(type) once per type.
#define FOGSLAM_FUZZ_LCM_TYPES(X)                                                         \
  X(ack_t) X(broker_decision_t) X(control_t) X(heartbeat_t) X(link_stats_t)               \
  X(location_update_t) X(particle_assignment_t) X(particle_migration_t)                   \
  X(resampling_plan_t) X(scan_t) X(step_result_t) X(tier_stats_t) X(tile_request_t)

// The key the secure_lcm harness's bus uses.
inline constexpr char kFuzzLcmKey[] = "fogslam-fuzz-key-0123456789";

#endif  // FOGSLAM_TESTS_FUZZ_LCM_TYPES_LIST_H_
