// SecureLcm over real LCM (udpm on loopback inside a private network namespace):
// authentic messages pass; foreign, forged, truncated, mistyped and replayed ones are
// counted and never reach a handler; reliable messages survive injected loss.
#include "fogslam_tiers/secure_lcm.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <set>

#include "fogslam/heartbeat_t.hpp"
#include "fogslam/scan_t.hpp"
#include "fogslam/step_result_t.hpp"

namespace fogslam_tiers {
namespace {

constexpr const char* kUrl = "udpm://239.255.76.67:7667?ttl=0";

SecureLcmOptions Options(const std::string& sender, const std::string& key = "secret") {
  SecureLcmOptions o;
  o.url = kUrl;
  o.sender = sender;
  o.key = key;
  o.retransmit_after_s = 0.02;
  return o;
}

fogslam::scan_t Scan(int64_t step) {
  fogslam::scan_t s{};
  s.step = step;
  s.num_ranges = 3;
  s.ranges = {1.0f, 2.0f, 3.0f};
  s.valid = {1, 1, 0};
  return s;
}

// The wire bytes of Scan(step) from "robot" with sequence number seq, signed for SCAN.
std::vector<uint8_t> SignedScan(int64_t step, int64_t seq) {
  auto s = Scan(step);
  s.sender = "robot";
  s.seq = seq;
  MessageAuthenticator("secret").Sign("SCAN", &s);
  return MessageAuthenticator::EncodeMessage(s);
}

// Pumps both ends until `done` or the deadline; returns done().
template <typename Done>
bool PumpUntil(SecureLcm& a, SecureLcm& b, Done done, double seconds = 5.0) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (!done() && std::chrono::steady_clock::now() < end) {
    a.Handle(5);
    b.Handle(5);
  }
  return done();
}

class SecureLcmTest : public ::testing::Test {
 protected:
  SecureLcmTest() : robot_(Options("robot")), edge_(Options("edge")) {
    edge_.Subscribe<fogslam::scan_t>("SCAN", [this](const fogslam::scan_t& s) {
      received_.push_back(s.step);
    });
  }
  SecureLcm robot_;
  SecureLcm edge_;
  std::vector<int64_t> received_;
};

TEST_F(SecureLcmTest, AuthenticMessageArrives) {
  auto scan = Scan(1);
  const int64_t bytes = robot_.Publish("SCAN", &scan);
  ASSERT_TRUE(PumpUntil(robot_, edge_, [&] { return !received_.empty(); }));
  EXPECT_EQ(received_, std::vector<int64_t>{1});
  EXPECT_EQ(edge_.bytes_received().at("SCAN"), bytes);
  EXPECT_EQ(robot_.bytes_sent().at("SCAN"), bytes);
  EXPECT_EQ(edge_.rejected().Total(), 0);
}

TEST_F(SecureLcmTest, ForeignKeyIsRejected) {
  SecureLcm intruder(Options("robot", "other-key"));
  auto scan = Scan(2);
  intruder.Publish("SCAN", &scan);
  ASSERT_TRUE(PumpUntil(intruder, edge_, [&] { return edge_.rejected().bad_hmac >= 1; }));
  EXPECT_TRUE(received_.empty());
}

TEST_F(SecureLcmTest, ForgedTruncatedMistypedAndReplayedAreCounted) {
  MessageAuthenticator auth("secret");
  // Forged: signed, then altered.
  auto forged = Scan(3);
  forged.sender = "robot";
  forged.seq = 1;
  auth.Sign("SCAN", &forged);
  forged.ranges[0] = 9.0f;
  auto forged_bytes = MessageAuthenticator::EncodeMessage(forged);
  robot_.raw().publish("SCAN", forged_bytes.data(), forged_bytes.size());
  // Truncated: a valid message cut short.
  auto good = Scan(4);
  good.sender = "robot";
  good.seq = 2;
  auth.Sign("SCAN", &good);
  auto good_bytes = MessageAuthenticator::EncodeMessage(good);
  robot_.raw().publish("SCAN", good_bytes.data(), good_bytes.size() - 5);
  // Mistyped: an authentic heartbeat on the scan channel.
  fogslam::heartbeat_t hb{};
  hb.sender = "robot";
  hb.seq = 3;
  auth.Sign("SCAN", &hb);
  auto hb_bytes = MessageAuthenticator::EncodeMessage(hb);
  robot_.raw().publish("SCAN", hb_bytes.data(), hb_bytes.size());
  // Signed for another channel.
  auto elsewhere = Scan(5);
  elsewhere.sender = "robot";
  elsewhere.seq = 4;
  auth.Sign("OTHER", &elsewhere);
  auto elsewhere_bytes = MessageAuthenticator::EncodeMessage(elsewhere);
  robot_.raw().publish("SCAN", elsewhere_bytes.data(), elsewhere_bytes.size());
  // Authentic, then replayed twice.
  for (int i = 0; i < 3; ++i) robot_.raw().publish("SCAN", good_bytes.data(), good_bytes.size());

  // The HMAC is checked on the wire bytes before decoding: the cut-short copy fails it
  // (bad_hmac, as the forged one and the one signed for another channel); the heartbeat
  // has another type's fingerprint (undecodable).
  ASSERT_TRUE(PumpUntil(robot_, edge_, [&] {
    const auto& r = edge_.rejected();
    return r.bad_hmac >= 3 && r.undecodable >= 1 && r.replayed >= 2;
  }));
  EXPECT_EQ(received_, std::vector<int64_t>{4});
  EXPECT_EQ(edge_.rejected().bad_hmac, 3);
  EXPECT_EQ(edge_.rejected().undecodable, 1);
  EXPECT_EQ(edge_.rejected().replayed, 2);
}

// Length fields LCM's generated decoders trust (a string of length <= 0 makes them
// throw, an array's count is allocated before it is read): a forged message is refused
// by its HMAC before any decoding; an authentic one (signed on its bytes) is counted as
// undecodable; either way the receiver goes on.
TEST_F(SecureLcmTest, HostileLengthFieldsAreRefusedNotFatal) {
  MessageAuthenticator auth("secret");
  const auto good = SignedScan(6, 1);
  const auto sign_bytes = [&](std::vector<uint8_t> b) {
    std::fill(b.end() - 32, b.end(), 0);
    const auto mac = auth.Compute("SCAN", b.data(), b.size());
    std::copy(mac.begin(), mac.end(), b.end() - 32);
    return b;
  };
  // After the 8-byte fingerprint and the 8-byte utime: the sender's 4-byte length.
  for (const uint8_t top : {uint8_t{0x00}, uint8_t{0xff}}) {
    auto bytes = good;
    for (int i = 16; i < 20; ++i) bytes[i] = top;
    robot_.raw().publish("SCAN", bytes.data(), bytes.size());  // forged
    bytes = sign_bytes(bytes);
    robot_.raw().publish("SCAN", bytes.data(), bytes.size());  // authentic, malformed
  }
  ASSERT_TRUE(PumpUntil(robot_, edge_, [&] {
    return edge_.rejected().bad_hmac >= 2 && edge_.rejected().undecodable >= 2;
  }));
  robot_.raw().publish("SCAN", good.data(), good.size());
  ASSERT_TRUE(PumpUntil(robot_, edge_, [&] { return !received_.empty(); }));
  EXPECT_EQ(received_, std::vector<int64_t>{6});
  EXPECT_EQ(edge_.rejected().bad_hmac, 2);
  EXPECT_EQ(edge_.rejected().undecodable, 2);
}

// A sender that restarts is heard at once (its numbers start at the wall clock), and
// from its new incarnation's first message on, nothing of the previous one passes:
// neither a replay of a message the edge saw nor one it never saw (captured elsewhere).
// The new incarnation's own reordered messages still pass.
TEST_F(SecureLcmTest, ANewIncarnationEndsThePreviousOne) {
  const auto signed_scan = SignedScan;
  const auto send = [&](const std::vector<uint8_t>& bytes) {
    robot_.raw().publish("SCAN", bytes.data(), bytes.size());
  };
  const int64_t old_start = 1700000000000000;             // the first incarnation
  const int64_t new_start = old_start + 30 * 1000000 + 7;  // restarted 30 s later
  const auto old_seen = signed_scan(1, old_start + 1);
  const auto old_unseen = signed_scan(2, old_start + 2);  // never reached the edge
  send(old_seen);
  ASSERT_TRUE(PumpUntil(robot_, edge_, [&] { return received_.size() == 1; }));
  send(signed_scan(12, new_start + 2));  // the new incarnation, out of order
  send(signed_scan(11, new_start + 1));
  ASSERT_TRUE(PumpUntil(robot_, edge_, [&] { return received_.size() == 3; }));
  send(old_seen);
  send(old_unseen);
  send(signed_scan(3, old_start + 3));
  ASSERT_TRUE(PumpUntil(robot_, edge_, [&] { return edge_.rejected().replayed >= 3; }));
  send(signed_scan(13, new_start + 3));
  ASSERT_TRUE(PumpUntil(robot_, edge_, [&] { return received_.size() == 4; }));
  EXPECT_EQ(received_, (std::vector<int64_t>{1, 12, 11, 13}));
  EXPECT_EQ(edge_.rejected().replayed, 3);
  EXPECT_EQ(edge_.rejected().bad_hmac, 0);
}

TEST(SecureLcmReliable, EveryMessageArrivesOnceDespiteLoss) {
  SecureLcmOptions lossy = Options("cloud");
  lossy.drop_probability = 0.3;
  lossy.drop_seed = 7;
  SecureLcm edge(Options("edge"));
  SecureLcm cloud(lossy);
  std::multiset<int64_t> got;
  cloud.Subscribe<fogslam::step_result_t>(
      "ASSIGN", [&](const fogslam::step_result_t& m) { got.insert(m.step); },
      /*acknowledge=*/true);
  constexpr int kMessages = 60;
  int gave_up = 0;
  for (int i = 0; i < kMessages; ++i) {
    fogslam::step_result_t m{};
    m.step = i;
    edge.PublishReliable("ASSIGN", &m, "cloud", [&] { ++gave_up; });
  }
  ASSERT_TRUE(PumpUntil(edge, cloud, [&] { return edge.pending_reliable() == 0; }, 20.0));
  EXPECT_EQ(gave_up, 0);
  ASSERT_EQ(got.size(), static_cast<size_t>(kMessages));
  for (int i = 0; i < kMessages; ++i) EXPECT_EQ(got.count(i), 1u) << i;
  EXPECT_GT(cloud.rejected().injected_drops, 0);
  EXPECT_GT(edge.retransmissions(), 0);
}

TEST(SecureLcmReliable, GivesUpOnASilentReceiver) {
  SecureLcmOptions o = Options("edge");
  o.max_attempts = 3;
  SecureLcm edge(o);
  SecureLcm nobody(Options("cloud"));  // never subscribes, never acknowledges
  int gave_up = 0;
  fogslam::step_result_t m{};
  edge.PublishReliable("ASSIGN", &m, "cloud", [&] { ++gave_up; });
  ASSERT_TRUE(PumpUntil(edge, nobody, [&] { return gave_up == 1; }, 10.0));
  EXPECT_EQ(edge.pending_reliable(), 0u);
  EXPECT_EQ(edge.retransmissions(), 2);
}

// The edge's coordinator and its own worker share one instance: a reliable message to
// this instance's own id is handed over in-process, once, through the same checks, and
// nothing of it reaches the bus (another instance on the same URL never sees it).
TEST(SecureLcmReliable, ToItselfIsHandedOverInProcess) {
  SecureLcm edge(Options("edge"));
  SecureLcm spy(Options("spy"));
  std::vector<int64_t> got, spied;
  edge.Subscribe<fogslam::step_result_t>(
      "WORK_edge", [&](const fogslam::step_result_t& m) {
        got.push_back(m.step);
        if (m.step == 1) {  // a handler's own message to itself comes in the same Handle()
          fogslam::step_result_t next{};
          next.step = 2;
          edge.PublishReliable("WORK_edge", &next, "edge");
        }
      },
      /*acknowledge=*/true);
  spy.Subscribe<fogslam::step_result_t>(
      "WORK_edge", [&](const fogslam::step_result_t& m) { spied.push_back(m.step); });
  fogslam::step_result_t m{};
  m.step = 1;
  edge.PublishReliable("WORK_edge", &m, "edge");
  EXPECT_EQ(edge.pending_reliable(), 0u);  // nothing to acknowledge
  EXPECT_TRUE(got.empty());                // not from inside PublishReliable
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(edge.Handle(1000), 2);
  // Not waited on LCM for the timeout: the messages were already here.
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 0.5);
  EXPECT_EQ(got, (std::vector<int64_t>{1, 2}));
  EXPECT_EQ(edge.local_deliveries(), 2);
  EXPECT_EQ(edge.bytes_sent().count("WORK_edge"), 0u);
  EXPECT_EQ(edge.bytes_sent().count(kAckChannel), 0u);
  EXPECT_EQ(edge.rejected().Total(), 0);
  PumpUntil(edge, spy, [] { return false; }, 0.3);
  EXPECT_TRUE(spied.empty());
  EXPECT_EQ(got.size(), 2u);
  // To its own id on a channel it does not subscribe to: published as before (another
  // instance with that id may be the one listening), and resent until acknowledged.
  fogslam::step_result_t other{};
  edge.PublishReliable("WORK_other", &other, "edge");
  EXPECT_EQ(edge.local_deliveries(), 2);
  EXPECT_EQ(edge.pending_reliable(), 1u);
  EXPECT_GT(edge.bytes_sent().at("WORK_other"), 0);
}

// The edge on two buses (robot-edge A, edge-cloud B): what it sends a cloud worker, and
// its acks of the cloud's messages, go onto B directly, so a listener on A never sees
// them; broadcasts stay on A. A sender is heard only on the bus it lives on: the copy a
// bridge relays from the other bus is dropped unread, and counted.
TEST(SecureLcmTwoBuses, ToAFarSenderGoesStraightOntoItsBus) {
  constexpr const char* kFarUrl = "udpm://239.255.76.67:7668?ttl=0";
  SecureLcmOptions eo = Options("edge");
  eo.far_url = kFarUrl;
  eo.far_senders = {"cloud"};
  SecureLcm edge(eo);
  SecureLcmOptions co = Options("cloud");
  co.url = kFarUrl;
  SecureLcm cloud(co);
  SecureLcm robot(Options("robot"));
  SecureLcm cloud_on_a(Options("cloud"));  // a relayed copy of the cloud's traffic
  SecureLcmOptions ro = Options("robot");
  ro.url = kFarUrl;
  SecureLcm robot_on_b(ro);  // a relayed copy of the robot's traffic
  std::vector<int64_t> at_cloud, at_robot, at_edge, beats_robot, beats_cloud;
  cloud.Subscribe<fogslam::scan_t>(
      "WORK_cloud", [&](const fogslam::scan_t& m) { at_cloud.push_back(m.step); }, true);
  robot.Subscribe<fogslam::scan_t>("WORK_cloud",
                                   [&](const fogslam::scan_t& m) { at_robot.push_back(m.step); });
  edge.Subscribe<fogslam::step_result_t>(
      "RESULT", [&](const fogslam::step_result_t& m) { at_edge.push_back(m.step); }, true);
  robot.Subscribe<fogslam::heartbeat_t>(
      "HB", [&](const fogslam::heartbeat_t& m) { beats_robot.push_back(m.last_step); });
  cloud.Subscribe<fogslam::heartbeat_t>(
      "HB", [&](const fogslam::heartbeat_t& m) { beats_cloud.push_back(m.last_step); });
  std::vector<SecureLcm*> all = {&edge, &cloud, &robot, &cloud_on_a, &robot_on_b};
  auto pump = [&](auto done, double seconds) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (!done() && std::chrono::steady_clock::now() < end)
      for (SecureLcm* l : all) l->Handle(2);
    return done();
  };
  fogslam::scan_t work = Scan(7);
  edge.PublishReliable("WORK_cloud", &work, "cloud");
  // Acknowledged over B: the cloud's ack is heard on the bus the cloud lives on.
  EXPECT_TRUE(pump([&] { return at_cloud.size() == 1 && edge.pending_reliable() == 0; }, 5.0));
  fogslam::step_result_t result{};
  result.step = 7;
  cloud.PublishReliable("RESULT", &result, "edge");
  EXPECT_TRUE(pump([&] { return at_edge.size() == 1 && cloud.pending_reliable() == 0; }, 5.0));
  // Relayed copies: the cloud heard on A, the robot heard on B.
  fogslam::step_result_t copy{};
  copy.step = 8;
  cloud_on_a.Publish("RESULT", &copy);
  robot_on_b.Publish("RESULT", &copy);
  fogslam::heartbeat_t hb{};
  hb.last_step = 3;
  edge.Publish("HB", &hb);
  pump([&] { return edge.relayed_copies_dropped() >= 2 && beats_robot.size() == 1; }, 5.0);
  pump([] { return false; }, 0.3);  // anything late would arrive now
  EXPECT_EQ(at_cloud, (std::vector<int64_t>{7}));
  EXPECT_TRUE(at_robot.empty());  // the edge's message to the cloud never went on A
  EXPECT_EQ(at_edge, (std::vector<int64_t>{7}));
  EXPECT_EQ(edge.relayed_copies_dropped(), 2);
  EXPECT_EQ(edge.rejected().Total(), 0);
  EXPECT_EQ(beats_robot, (std::vector<int64_t>{3}));  // a broadcast stays on A
  EXPECT_TRUE(beats_cloud.empty());
  EXPECT_EQ(edge.far_publish_failures(), 0);
  EXPECT_EQ(edge.retransmissions(), 0);
}

int ThreadCount() {
  int n = 0;
  for (const auto& entry : std::filesystem::directory_iterator("/proc/self/task")) {
    (void)entry;
    ++n;
  }
  return n;
}

// A publish-only instance (the tiers' heartbeat publishers) is heard, opens no receive
// thread (so a flood on its bus costs it nothing), and refuses to receive.
TEST(SecureLcmReceiveMode, PublishOnlyIsHeardAndTakesNothingIn) {
  SecureLcm edge(Options("edge"));  // receives; also starts any runtime's own threads
  std::vector<int64_t> beats;
  edge.Subscribe<fogslam::heartbeat_t>(
      "HEARTBEAT", [&](const fogslam::heartbeat_t& m) { beats.push_back(m.num_particles); });
  const int before = ThreadCount();
  SecureLcmOptions po = Options("robot");
  po.receive = ReceiveMode::kPublishOnly;
  SecureLcm robot(po);
  fogslam::heartbeat_t hb{};
  hb.num_particles = 7;
  robot.Publish("HEARTBEAT", &hb);
  EXPECT_EQ(ThreadCount(), before);
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (beats.empty() && std::chrono::steady_clock::now() < end) edge.Handle(5);
  EXPECT_EQ(beats, std::vector<int64_t>{7});
  EXPECT_THROW(robot.Handle(0), std::logic_error);
  EXPECT_THROW(robot.Subscribe<fogslam::heartbeat_t>("HEARTBEAT", [](const auto&) {}),
               std::logic_error);
  auto scan = Scan(1);
  EXPECT_THROW(robot.PublishReliable("SCAN", &scan, "edge"), std::logic_error);
  EXPECT_EQ(ThreadCount(), before);
  // A receiving instance is what adds LCM's receive thread.
  SecureLcm listener(Options("cloud"));
  EXPECT_EQ(ThreadCount(), before + 1);
}

// An instance that takes no acks still gets its subscriptions, and cannot publish
// reliably (nothing would hear the acks).
TEST(SecureLcmReceiveMode, SubscriptionsOnlyGetsItsSubscriptions) {
  SecureLcmOptions lo = Options("edge-liveness");
  lo.receive = ReceiveMode::kSubscriptionsOnly;
  SecureLcm watcher(lo);
  SecureLcm robot(Options("robot"));
  std::vector<int64_t> beats;
  watcher.Subscribe<fogslam::heartbeat_t>(
      "HEARTBEAT", [&](const fogslam::heartbeat_t& m) { beats.push_back(m.num_particles); });
  fogslam::heartbeat_t hb{};
  hb.num_particles = 3;
  robot.Publish("HEARTBEAT", &hb);
  ASSERT_TRUE(PumpUntil(robot, watcher, [&] { return !beats.empty(); }));
  EXPECT_EQ(beats, std::vector<int64_t>{3});
  auto scan = Scan(1);
  EXPECT_THROW(watcher.PublishReliable("SCAN", &scan, "robot"), std::logic_error);
  EXPECT_EQ(watcher.rejected().Total(), 0);
}

// Two robots' lanes on one bus: the same worker ids, the same channel names, each lane
// hears only its own (reliable messages and their acks included), and a lane's message
// copied onto another lane's channel fails its HMAC.
TEST(SecureLcmLanes, EachLaneHearsOnlyItsOwn) {
  auto lane = [](const std::string& sender, const std::string& prefix) {
    SecureLcmOptions o = Options(sender);
    o.channel_prefix = prefix;
    return o;
  };
  SecureLcm robot1(lane("robot", "ROBOT1_")), edge1(lane("edge", "ROBOT1_"));
  SecureLcm robot2(lane("robot", "ROBOT2_")), edge2(lane("edge", "ROBOT2_"));
  std::vector<int64_t> got1, got2;
  edge1.Subscribe<fogslam::scan_t>(
      "SCAN", [&](const fogslam::scan_t& s) { got1.push_back(s.step); }, true);
  edge2.Subscribe<fogslam::scan_t>(
      "SCAN", [&](const fogslam::scan_t& s) { got2.push_back(s.step); }, true);
  auto a = Scan(1), b = Scan(2);
  robot1.PublishReliable("SCAN", &a, "edge");
  robot2.PublishReliable("SCAN", &b, "edge");
  auto pump = [&] {
    for (SecureLcm* l : {&robot1, &edge1, &robot2, &edge2}) l->Handle(2);
  };
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while ((robot1.pending_reliable() > 0 || robot2.pending_reliable() > 0) &&
         std::chrono::steady_clock::now() < end)
    pump();
  EXPECT_EQ(robot1.pending_reliable(), 0u);
  EXPECT_EQ(robot2.pending_reliable(), 0u);
  EXPECT_EQ(got1, std::vector<int64_t>{1});
  EXPECT_EQ(got2, std::vector<int64_t>{2});
  // The counts are by the channel as the API names it.
  EXPECT_GT(edge1.bytes_received().at("SCAN"), 0);
  EXPECT_EQ(edge1.Wire("SCAN"), "ROBOT1_SCAN");
  // Lane 1's bytes replayed onto lane 2's channel: refused.
  auto c = Scan(3);
  c.sender = "robot";
  c.seq = 1;
  MessageAuthenticator("secret").Sign("ROBOT1_SCAN", &c);
  const auto bytes = MessageAuthenticator::EncodeMessage(c);
  robot2.raw().publish("ROBOT2_SCAN", bytes.data(), static_cast<unsigned int>(bytes.size()));
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(300);
  while (edge2.rejected().bad_hmac == 0 && std::chrono::steady_clock::now() < until) pump();
  EXPECT_EQ(edge2.rejected().bad_hmac, 1);
  EXPECT_EQ(got2, std::vector<int64_t>{2});
}

TEST(SecureLcmOptions, ValidateNamesTheField) {
  SecureLcmOptions o = Options("edge");
  o.key = "";
  EXPECT_NE(o.Validate().find("key"), std::string::npos);
  o = Options("edge");
  o.drop_probability = 1.5;
  EXPECT_NE(o.Validate().find("drop_probability"), std::string::npos);
  o = Options("edge");
  o.retransmit_after_s = -1;
  EXPECT_NE(o.Validate().find("retransmit_after_s"), std::string::npos);
  EXPECT_THROW(SecureLcm bad(o), std::invalid_argument);
  o = Options("edge");
  o.far_senders = {"cloud"};
  EXPECT_NE(o.Validate().find("far_senders"), std::string::npos);
  o.far_url = kUrl;
  EXPECT_NE(o.Validate().find("far_url"), std::string::npos);
  o.far_url = "udpm://239.255.76.67:7668?ttl=0";
  o.far_senders = {"edge"};
  EXPECT_NE(o.Validate().find("own sender id"), std::string::npos);
  o.far_senders = {};
  EXPECT_NE(o.Validate().find("far_senders"), std::string::npos);
  o.far_senders = {"cloud"};
  EXPECT_EQ(o.Validate(), "");
  o.channel_prefix = "ROBOT.1";
  EXPECT_NE(o.Validate().find("channel_prefix"), std::string::npos);
  o.channel_prefix = "ROBOT_1";
  EXPECT_EQ(o.Validate(), "");
}

}  // namespace
}  // namespace fogslam_tiers
