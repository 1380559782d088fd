// Every fogslam LCM type survives encode/decode unchanged, a truncated buffer is
// rejected, and a message crosses real LCM (udpm on loopback, in a private network
// namespace: see in-netns).
#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include <chrono>
#include <thread>
#include <vector>

#include "fogslam/ack_t.hpp"
#include "fogslam/broker_decision_t.hpp"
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

namespace {

template <typename T>
std::vector<uint8_t> Encode(const T& msg) {
  std::vector<uint8_t> buf(msg.getEncodedSize());
  EXPECT_EQ(msg.encode(buf.data(), 0, static_cast<int>(buf.size())), static_cast<int>(buf.size()));
  return buf;
}

// Decoding then re-encoding gives the same bytes, and any truncation fails to decode.
template <typename T>
void ExpectRoundTrip(const T& msg) {
  const std::vector<uint8_t> bytes = Encode(msg);
  T decoded;
  ASSERT_EQ(decoded.decode(bytes.data(), 0, static_cast<int>(bytes.size())),
            static_cast<int>(bytes.size()));
  EXPECT_EQ(Encode(decoded), bytes);
  for (size_t cut : {size_t{0}, size_t{7}, bytes.size() / 2, bytes.size() - 1}) {
    T partial;
    EXPECT_LT(partial.decode(bytes.data(), 0, static_cast<int>(cut)), 0) << "cut at " << cut;
  }
}

fogslam::scan_t MakeScan() {
  fogslam::scan_t s;
  s.utime = 1700000000000000;
  s.sender = "robot";
  s.seq = 42;
  s.step = 7;
  s.ipc_timestamp = 1234.5;
  s.odom_x = 1.0;
  s.odom_y = -2.0;
  s.odom_theta = 0.3;
  s.laser_x = 0.1;
  s.laser_y = 0.0;
  s.laser_theta = 0.0;
  s.angle_min = -1.5707963f;
  s.angle_increment = 0.0174533f;
  s.max_range = 81.83f;
  s.num_ranges = 180;
  for (int i = 0; i < s.num_ranges; ++i) {
    s.ranges.push_back(0.5f + 0.01f * i);
    s.valid.push_back(i % 17 == 0 ? 0 : 1);
  }
  for (int i = 0; i < 32; ++i) s.hmac[i] = static_cast<uint8_t>(i);
  return s;
}

TEST(LcmTypes, ScanRoundTrip) { ExpectRoundTrip(MakeScan()); }

TEST(LcmTypes, StepResultRoundTrip) {
  fogslam::step_result_t m;
  m.sender = "cloud-1";
  m.step = 3;
  m.compute_s = 0.012;
  for (int i = 0; i < 5; ++i) {
    fogslam::particle_result_t r;
    r.particle_id = i;
    r.log_weight = -10.0 * i;
    r.x = i;
    r.y = -i;
    r.theta = 0.1 * i;
    r.match_ok = i % 2 == 0;
    m.results.push_back(r);
  }
  m.num_results = static_cast<int32_t>(m.results.size());
  ExpectRoundTrip(m);
}

TEST(LcmTypes, MigrationRoundTrip) {
  fogslam::particle_migration_t m;
  m.sender = "edge";
  m.destination = "cloud-2";
  m.particle_id = 11;
  m.resolution = 0.05f;
  m.tile_size = 64;
  for (int i = 0; i < 4; ++i) {
    m.tile_tx.push_back(i);
    m.tile_ty.push_back(-i);
    m.tile_hashes.push_back(int64_t{0x1234567890} * (i + 1));
  }
  m.num_tile_refs = 4;
  fogslam::tile_t t;
  t.tx = 1;
  t.ty = -1;
  t.hash = m.tile_hashes[1];
  t.data = {1, 2, 3, 4, 5};
  t.num_bytes = 5;
  m.tiles.push_back(t);
  m.num_tiles = 1;
  m.batch = {9, 8, 7, 6};
  m.batch_bytes = 4;
  m.state = {9, 8, 7};
  m.state_bytes = 3;
  ExpectRoundTrip(m);
}

TEST(LcmTypes, CoordinationRoundTrips) {
  fogslam::particle_assignment_t a;
  a.worker = "robot";
  a.particle_ids = {0, 1, 2};
  a.num_particles = 3;
  ExpectRoundTrip(a);

  fogslam::resampling_plan_t p;
  p.child_ids = {0, 1};
  p.parent_ids = {1, 1};
  p.destinations = {"edge", "cloud"};
  p.anchor_ids = {-2, 0};
  p.anchor_steps = {7, 3};
  p.num_children = 2;
  ExpectRoundTrip(p);

  fogslam::tile_request_t r;
  r.holder = "edge";
  r.hashes = {1, 2, 3};
  r.num_hashes = 3;
  r.state_ids = {4};
  r.num_states = 1;
  ExpectRoundTrip(r);

  fogslam::location_update_t l;
  l.x = 1.5;
  l.covariance[4] = 0.01;
  l.neff = 12.5;
  ExpectRoundTrip(l);

  fogslam::broker_decision_t d;
  d.policy = "ilp";
  d.status = "optimal";
  d.reason = "start";
  d.workers = {"robot", "edge", "cloud"};
  d.particles = {5, 20, 95};
  d.num_workers = 3;
  ExpectRoundTrip(d);

  fogslam::ack_t k;
  k.acked_sender = "edge";
  k.acked_seq = 99;
  k.ok = true;
  ExpectRoundTrip(k);
}

TEST(LcmTypes, StatsRoundTrips) {
  fogslam::heartbeat_t h;
  h.role = "cloud";
  h.cores = 4;
  ExpectRoundTrip(h);
  fogslam::tier_stats_t t;
  t.role = "edge";
  t.step_ms = 3.5;
  ExpectRoundTrip(t);
  fogslam::link_stats_t l;
  l.link = "edge-cloud";
  l.bandwidth_mbps = 15.0;
  ExpectRoundTrip(l);
}

TEST(LcmTypes, ArrayLengthMismatchIsNotEncoded) {
  fogslam::scan_t s = MakeScan();
  s.num_ranges = 181;  // one more than the vectors hold
  s.ranges.resize(181);  // keep encode in bounds; valid stays short
  std::vector<uint8_t> buf(s.getEncodedSize());
  EXPECT_LT(s.encode(buf.data(), 0, static_cast<int>(buf.size()) - 1), 0);
}

struct Receiver {
  int count_ = 0;
  std::string channel_;
  fogslam::scan_t last_;
};

// A function handler, not LCM's member-function one: GCC 12's -fsanitize=vptr misreports
// the call through a pointer to member function in lcm-cpp-impl.hpp (LCMMHSubscription)
// as a member access within a bogus address (clang does not), which would stop this test
// under `make check-asan`.
// The production code subscribes the same way (SecureLcm).
void OnScan(const lcm::ReceiveBuffer*, const std::string& channel, const fogslam::scan_t* msg,
            Receiver* receiver) {
  receiver->channel_ = channel;
  receiver->last_ = *msg;
  ++receiver->count_;
}

TEST(LcmTypes, ScanCrossesRealLcm) {
  lcm::LCM sub("udpm://239.255.76.67:7667?ttl=0");
  lcm::LCM pub("udpm://239.255.76.67:7667?ttl=0");
  ASSERT_TRUE(sub.good());
  ASSERT_TRUE(pub.good());
  Receiver receiver;
  sub.subscribeFunction("FOGSLAM_SCAN", &OnScan, &receiver);
  const fogslam::scan_t sent = MakeScan();
  // Retry publishing until the first message arrives: the subscription socket may need a
  // moment to join the group. The test fails if nothing arrives in 5 s.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (receiver.count_ == 0 && std::chrono::steady_clock::now() < deadline) {
    ASSERT_EQ(pub.publish("FOGSLAM_SCAN", &sent), 0);
    sub.handleTimeout(100);
  }
  ASSERT_GE(receiver.count_, 1);
  EXPECT_EQ(receiver.channel_, "FOGSLAM_SCAN");
  EXPECT_EQ(Encode(receiver.last_), Encode(sent));
}

}  // namespace
