// The tier nodes' ROS input and output, and parameter loading through a real parameter
// server: the test starts its own roscore on 127.0.0.1 (ctest runs it in a private
// network namespace, tests/integration/in-netns, so the master's traffic stays inside)
// and is itself the ROS node. Waits are for liveness only (generous deadlines); what is
// asserted is content.
#include "fogslam_ros/ros_io.h"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <ros/callback_queue.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <tf2_msgs/TFMessage.h>
#include <topic_tools/shape_shifter.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "fogslam_io/geometry.h"
#include "fogslam_io/log_reader.h"
#include "fogslam_io/map_writers.h"
#include "fogslam_io/simulator.h"
#include "fogslam_ros/bag_writer.h"
#include "test_util.h"

namespace fogslam_ros {
namespace {

using fogslam_test::TempDir;

int FreePort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a));
  socklen_t len = sizeof(a);
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  ::close(fd);
  return ntohs(a.sin_port);
}

// roscore for the whole test binary, and ros::init.
class Roscore : public ::testing::Environment {
 public:
  void SetUp() override {
    const std::string uri = "http://127.0.0.1:" + std::to_string(FreePort());
    setenv("ROS_MASTER_URI", uri.c_str(), 1);
    setenv("ROS_IP", "127.0.0.1", 1);
    unsetenv("ROS_HOSTNAME");
    setenv("ROS_HOME", home_.path().c_str(), 1);
    const std::string port = uri.substr(uri.rfind(':') + 1);
    pid_ = ::fork();
    if (pid_ == 0) {
      ::setpgid(0, 0);
      ::prctl(PR_SET_PDEATHSIG, SIGTERM);  // never outlive the test, even when it is killed
      ::execlp("roscore", "roscore", "-p", port.c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
    ASSERT_GT(pid_, 0);
    int argc = 1;
    char name[] = "ros_io_test";
    char* argv[] = {name, nullptr};
    ros::init(argc, argv, "ros_io_test", ros::init_options::NoSigintHandler);
    const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(60.0);
    while (!ros::master::check()) {
      ASSERT_LT(ros::WallTime::now(), deadline) << "roscore did not come up at " << uri;
      ros::WallDuration(0.2).sleep();
    }
    ros::start();
  }
  void TearDown() override {
    ros::shutdown();
    if (pid_ > 0) {
      ::kill(-pid_, SIGINT);
      int status = 0;
      ::waitpid(pid_, &status, 0);
    }
  }

 private:
  TempDir home_;
  pid_t pid_ = -1;
};
const auto* const kRoscore = ::testing::AddGlobalTestEnvironment(new Roscore);

// Spins until `done` or the (liveness) deadline.
bool SpinUntil(const std::function<bool()>& done, double seconds = 30.0) {
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(seconds);
  while (!done()) {
    if (ros::WallTime::now() > deadline) return false;
    ros::spinOnce();
    ros::WallDuration(0.005).sleep();
  }
  return true;
}

template <typename Pub>
bool WaitForSubscribers(const Pub& pub, uint32_t n = 1) {
  return SpinUntil([&] { return pub.getNumSubscribers() >= n; });
}

// The simulated world's first scans as a bag (via fogslam convert's library) and as the
// bag reader reads them: what the robot's driver would publish, and what must come out.
struct Recording {
  TempDir dir;
  std::string bag;
  std::vector<fogslam_io::LaserScan> expected;
  Recording(int scans) {
    fogslam_io::SimulatorOptions so;
    so.seed = 11;
    so.laser_offset_x_m = 0.2;
    const auto run = fogslam_io::Simulate(so);
    fogslam_io::WriteSimulation(run, so, fogslam_io::BuildOfficeWorld(so.resolution_m),
                                dir / "sim");
    ConvertOptions co;
    co.log_path = dir / "sim/sim.clf";
    co.bag_path = bag = dir / "sim.bag";
    co.max_scans = scans;
    ConvertLogToBag(co);
    auto reader = fogslam_io::OpenLog(bag);
    fogslam_io::LaserScan s;
    while (reader->Next(&s)) expected.push_back(s);
  }
};

void ExpectSame(const std::vector<fogslam_io::LaserScan>& want,
                const std::vector<fogslam_io::LaserScan>& got) {
  for (size_t k = 0; k < want.size(); ++k) {
    if (k >= got.size() || want[k].ipc_timestamp != got[k].ipc_timestamp) {
      ADD_FAILURE() << "scan " << k << " (stamp " << std::to_string(want[k].ipc_timestamp)
                    << ") is the first not delivered in order";
      break;
    }
  }
  ASSERT_EQ(want.size(), got.size());
  for (size_t k = 0; k < want.size(); ++k) {
    SCOPED_TRACE("scan " + std::to_string(k));
    EXPECT_EQ(want[k].ipc_timestamp, got[k].ipc_timestamp);
    EXPECT_NEAR(want[k].odom.x, got[k].odom.x, 1e-9);
    EXPECT_NEAR(want[k].odom.y, got[k].odom.y, 1e-9);
    EXPECT_NEAR(fogslam_io::NormalizeAngle(want[k].odom.theta - got[k].odom.theta), 0.0, 1e-9);
    EXPECT_NEAR(want[k].laser_offset.x, got[k].laser_offset.x, 1e-12);
    EXPECT_EQ(want[k].valid, got[k].valid);
  }
}

// Replays the bag's messages in order onto live topics: tf_static and tf globally, scan and
// odom under `ns`.
void Replay(const std::string& bag_path, const std::string& ns, bool odom_topic) {
  ros::NodeHandle nh(ns);
  ros::NodeHandle root;
  ros::Publisher scan = nh.advertise<sensor_msgs::LaserScan>("scan", 100);
  ros::Publisher odom = nh.advertise<nav_msgs::Odometry>("odom", 100);
  ros::Publisher tf = root.advertise<tf2_msgs::TFMessage>("/tf", 100);
  ros::Publisher tf_static = root.advertise<tf2_msgs::TFMessage>("/tf_static", 10, true);
  ASSERT_TRUE(WaitForSubscribers(scan));
  ASSERT_TRUE(WaitForSubscribers(tf_static));
  if (odom_topic) {
    ASSERT_TRUE(WaitForSubscribers(odom));
  } else {
    ASSERT_TRUE(WaitForSubscribers(tf));
  }
  rosbag::Bag bag(bag_path);
  for (const rosbag::MessageInstance& m : rosbag::View(bag)) {
    const std::string topic = m.getTopic();
    if (topic == "/tf_static") tf_static.publish(m.instantiate<tf2_msgs::TFMessage>());
    if (topic == "/tf" && !odom_topic) tf.publish(m.instantiate<tf2_msgs::TFMessage>());
    if (topic == "/odom" && odom_topic) odom.publish(m.instantiate<nav_msgs::Odometry>());
    if (topic == "/scan") scan.publish(m.instantiate<sensor_msgs::LaserScan>());
    ros::spinOnce();
  }
}

TEST(ScanInput, OdometryFromTf) {
  Recording rec(25);
  NodeOptions o;
  std::vector<fogslam_io::LaserScan> got;
  ScanInput input(ros::NodeHandle("with_tf"), o,
                  [&](const fogslam_io::LaserScan& s) { got.push_back(s); });
  Replay(rec.bag, "with_tf", /*odom_topic=*/false);
  EXPECT_TRUE(SpinUntil([&] { return got.size() + input.scans_dropped() >= 25; }));
  EXPECT_EQ(input.scans_dropped(), 0);
  ExpectSame(rec.expected, got);
}

TEST(ScanInput, OdometryFromTopic) {
  Recording rec(25);
  NodeOptions o;
  o.odom_source = "topic";
  std::vector<fogslam_io::LaserScan> got;
  ScanInput input(ros::NodeHandle("with_topic"), o,
                  [&](const fogslam_io::LaserScan& s) { got.push_back(s); });
  Replay(rec.bag, "with_topic", /*odom_topic=*/true);
  EXPECT_TRUE(SpinUntil([&] { return got.size() + input.scans_dropped() >= 25; }));
  EXPECT_EQ(input.scans_dropped(), 0);
  ExpectSame(rec.expected, got);
}

// A scan stream whose stamps go back (as CARMEN logs converted to bags do): the late scan
// arrives after odometry stamped later than it and before its own sample. It must wait for
// that sample, not take the interpolation between its neighbours.
void StampsGoBack(const std::string& ns, bool odom_topic) {
  NodeOptions o;
  if (odom_topic) o.odom_source = "topic";
  std::vector<fogslam_io::LaserScan> got;
  ScanInput input(ros::NodeHandle(ns), o,
                  [&](const fogslam_io::LaserScan& s) { got.push_back(s); });
  ros::NodeHandle nh(ns);
  ros::NodeHandle root;
  ros::Publisher scan = nh.advertise<sensor_msgs::LaserScan>("scan", 100);
  ros::Publisher odom = nh.advertise<nav_msgs::Odometry>("odom", 100);
  ros::Publisher tf = root.advertise<tf2_msgs::TFMessage>("/tf", 100);
  ASSERT_TRUE(WaitForSubscribers(scan));
  if (odom_topic) {
    ASSERT_TRUE(WaitForSubscribers(odom));
  } else {
    ASSERT_TRUE(WaitForSubscribers(tf));
  }
  auto publish_odom = [&](double t, const fogslam_io::Pose2D& p) {
    if (odom_topic) {
      nav_msgs::Odometry m;
      m.header.stamp = ros::Time(t);
      m.header.frame_id = o.odom_frame;
      m.child_frame_id = o.base_frame;
      m.pose.pose.position.x = p.x;
      m.pose.pose.position.y = p.y;
      m.pose.pose.orientation.z = std::sin(p.theta / 2);
      m.pose.pose.orientation.w = std::cos(p.theta / 2);
      odom.publish(m);
    } else {
      tf2_msgs::TFMessage m;
      m.transforms.push_back(ToTransform(p, o.odom_frame, o.base_frame, ros::Time(t)));
      tf.publish(m);
    }
  };
  auto publish_scan = [&](double t) {
    sensor_msgs::LaserScan m;
    m.header.stamp = ros::Time(t);
    m.header.frame_id = o.base_frame;
    m.angle_min = -1.0f;
    m.angle_increment = 0.5f;
    m.angle_max = 1.0f;
    m.range_max = 10.0f;
    m.ranges = {2.0f, 2.5f, 3.0f, 2.5f, 2.0f};
    scan.publish(m);
  };
  const double t0 = 1000.0;
  publish_odom(t0, {0.0, 0.0, 0.0});
  publish_odom(t0 + 1.0, {1.0, 0.0, 0.2});
  publish_scan(t0);
  publish_scan(t0 + 1.0);
  ASSERT_TRUE(SpinUntil([&] { return got.size() >= 2; }));
  // Stamped between the two: interpolation would give (0.5, 0, 0.1); its own sample is
  // off that line, and comes 0.05 s after the scan (tf_wait_s is 0.2 s).
  publish_scan(t0 + 0.5);
  SpinUntil([&] { return got.size() >= 3; }, 0.05);
  publish_odom(t0 + 0.5, {0.7, 0.3, 0.15});
  ASSERT_TRUE(SpinUntil([&] { return got.size() >= 3; }));
  EXPECT_EQ(input.scans_dropped(), 0);
  EXPECT_EQ(input.scans_interpolated_back(), 0);
  EXPECT_EQ(got[2].ipc_timestamp, t0 + 0.5);
  EXPECT_NEAR(got[2].odom.x, 0.7, 1e-9);
  EXPECT_NEAR(got[2].odom.y, 0.3, 1e-9);
  EXPECT_NEAR(got[2].odom.theta, 0.15, 1e-9);
  // One whose own sample never comes: interpolated after tf_wait_s, and counted.
  publish_odom(t0 + 2.0, {2.0, 0.0, 0.2});
  publish_scan(t0 + 2.0);
  ASSERT_TRUE(SpinUntil([&] { return got.size() >= 4; }));
  publish_scan(t0 + 1.5);
  ASSERT_TRUE(SpinUntil([&] { return got.size() >= 5; }));
  EXPECT_EQ(input.scans_interpolated_back(), 1);
  EXPECT_NEAR(got[4].odom.x, 1.5, 1e-9);
}

TEST(ScanInput, StampsGoingBackWaitForTheirOwnTf) { StampsGoBack("back_tf", false); }
TEST(ScanInput, StampsGoingBackWaitForTheirOwnOdometry) { StampsGoBack("back_topic", true); }

// Scans lost before the node (a gap in header.seq) are counted, not silently absent.
TEST(ScanInput, CountsScansThatNeverArrived) {
  NodeOptions o;
  std::vector<fogslam_io::LaserScan> got;
  ScanInput input(ros::NodeHandle("seq_gap"), o,
                  [&](const fogslam_io::LaserScan& s) { got.push_back(s); });
  ros::NodeHandle nh("seq_gap");
  ros::NodeHandle root;
  // Published as rosbag play does (a ShapeShifter), so the recorded seq goes out as is; a
  // typed publisher would number the messages itself.
  topic_tools::ShapeShifter shape;
  shape.morph(ros::message_traits::md5sum<sensor_msgs::LaserScan>(),
              ros::message_traits::datatype<sensor_msgs::LaserScan>(),
              ros::message_traits::definition<sensor_msgs::LaserScan>(), "");
  ros::Publisher scan = shape.advertise(nh, "scan", 100);
  ros::Publisher tf = root.advertise<tf2_msgs::TFMessage>("/tf", 100);
  ASSERT_TRUE(WaitForSubscribers(scan));
  ASSERT_TRUE(WaitForSubscribers(tf));
  const uint32_t seqs[] = {7, 8, 12, 13};  // 9, 10 and 11 lost on the way
  for (int k = 0; k < 4; ++k) {
    tf2_msgs::TFMessage t;
    t.transforms.push_back(
        ToTransform({0.1 * k, 0.0, 0.0}, o.odom_frame, o.base_frame, ros::Time(50.0 + k)));
    tf.publish(t);
    sensor_msgs::LaserScan m;
    m.header.seq = seqs[k];
    m.header.stamp = ros::Time(50.0 + k);
    m.header.frame_id = o.base_frame;
    m.angle_min = -0.5f;
    m.angle_increment = 0.5f;
    m.angle_max = 0.5f;
    m.range_max = 10.0f;
    m.ranges = {2.0f, 2.5f, 3.0f};
    std::vector<uint8_t> bytes(ros::serialization::serializationLength(m));
    ros::serialization::OStream out(bytes.data(), static_cast<uint32_t>(bytes.size()));
    ros::serialization::serialize(out, m);
    ros::serialization::IStream in(bytes.data(), static_cast<uint32_t>(bytes.size()));
    shape.read(in);
    scan.publish(shape);
    ASSERT_TRUE(SpinUntil([&] { return got.size() >= static_cast<size_t>(k + 1); }));
  }
  EXPECT_EQ(input.scans_missed(), 3);
  EXPECT_EQ(input.scans_dropped(), 0);
}

// At the end of a run (the robot tier's end_after_idle_s), a scan still waiting for its
// odometry is settled: dropped and counted, not left behind; one whose odometry came is
// delivered, and later scans go on as before.
TEST(ScanInput, FlushSettlesScansStillWaiting) {
  NodeOptions o;
  o.tf_wait_s = 1000.0;  // only Flush settles the waiting scan
  std::vector<fogslam_io::LaserScan> got;
  ScanInput input(ros::NodeHandle("flush"), o,
                  [&](const fogslam_io::LaserScan& s) { got.push_back(s); });
  ros::NodeHandle nh("flush");
  ros::NodeHandle root;
  ros::Publisher scan = nh.advertise<sensor_msgs::LaserScan>("scan", 100);
  ros::Publisher tf = root.advertise<tf2_msgs::TFMessage>("/tf", 100);
  ASSERT_TRUE(WaitForSubscribers(scan));
  ASSERT_TRUE(WaitForSubscribers(tf));
  auto scan_at = [&](double t) {
    sensor_msgs::LaserScan m;
    m.header.stamp = ros::Time(t);
    m.header.frame_id = o.base_frame;
    m.angle_min = -0.5f;
    m.angle_increment = 0.5f;
    m.angle_max = 0.5f;
    m.range_max = 10.0f;
    m.ranges = {2.0f, 2.5f, 3.0f};
    scan.publish(m);
  };
  auto tf_at = [&](double t, double x) {
    tf2_msgs::TFMessage msg;
    msg.transforms.push_back(ToTransform({x, 0.0, 0.0}, o.odom_frame, o.base_frame, ros::Time(t)));
    tf.publish(msg);
  };
  tf_at(70.0, 0.5);
  scan_at(70.0);
  ASSERT_TRUE(SpinUntil([&] { return got.size() == 1; }));
  EXPECT_NEAR(got[0].odom.x, 0.5, 1e-12);
  scan_at(71.0);  // its odometry never comes
  ros::WallDuration(0.3).sleep();
  for (int k = 0; k < 20; ++k) ros::spinOnce();
  EXPECT_EQ(got.size(), 1u);
  EXPECT_EQ(input.scans_dropped(), 0);
  input.Flush();
  EXPECT_EQ(got.size(), 1u);
  EXPECT_EQ(input.scans_dropped(), 1);
  tf_at(72.0, 0.7);
  scan_at(72.0);
  ASSERT_TRUE(SpinUntil([&] { return got.size() == 2; }));
  EXPECT_NEAR(got[1].odom.x, 0.7, 1e-12);
  EXPECT_EQ(input.scans_delivered(), 2);
}

mrpt::maps::COccupancyGridMap2D Grid() {
  mrpt::maps::COccupancyGridMap2D grid(-1.0f, 2.0f, -0.5f, 1.5f, 0.05f);
  for (unsigned x = 0; x < grid.getSizeX(); ++x) grid.setCell(x, 3, 0.05f);
  for (unsigned x = 0; x < grid.getSizeX(); x += 2) grid.setCell(x, 10, 0.95f);
  return grid;
}

TEST(SlamOutput, MapPoseTransformAndSaveMap) {
  TempDir dir;
  NodeOptions o;
  o.map_publish_period_s = 1000.0;  // only the first and forced updates publish
  o.save_map_stem = dir / "saved";
  // The node under test serves ~save_map from its own queue and thread, as a nodelet
  // manager would; the test's subscribers use the global queue (spinOnce).
  ros::CallbackQueue queue;
  ros::NodeHandle nh("out"), pnh("~/out");
  nh.setCallbackQueue(&queue);
  pnh.setCallbackQueue(&queue);
  SlamOutput out(nh, pnh, o);
  ros::AsyncSpinner spinner(1, &queue);
  spinner.start();
  nav_msgs::OccupancyGrid::ConstPtr map;
  nav_msgs::MapMetaData::ConstPtr meta;
  geometry_msgs::PoseWithCovarianceStamped::ConstPtr pose;
  ros::NodeHandle test_nh("out");
  auto s1 = test_nh.subscribe<nav_msgs::OccupancyGrid>("map", 1, [&](const auto& m) { map = m; });
  auto s2 =
      test_nh.subscribe<nav_msgs::MapMetaData>("map_metadata", 1, [&](const auto& m) { meta = m; });
  auto s3 = test_nh.subscribe<geometry_msgs::PoseWithCovarianceStamped>(
      "pose", 1, [&](const auto& m) { pose = m; });
  tf2_ros::Buffer buffer;
  tf2_ros::TransformListener listener(buffer);

  // Before a map, ~save_map says so.
  std_srvs::Trigger trigger;
  ASSERT_TRUE(ros::service::waitForService("/ros_io_test/out/save_map", 30000));
  ASSERT_TRUE(ros::service::call("/ros_io_test/out/save_map", trigger));
  EXPECT_FALSE(trigger.response.success);
  EXPECT_EQ(trigger.response.message, "no map yet");

  const auto grid = Grid();
  const ros::Time stamp(1700000000, 0);
  EXPECT_TRUE(out.UpdateMap(grid, stamp));   // the first map always goes out
  EXPECT_FALSE(out.UpdateMap(grid, stamp));  // then at most once per period
  ASSERT_TRUE(SpinUntil([&] { return map && meta; }));
  const auto want = ToOccupancyGrid(grid, "map", stamp);
  EXPECT_EQ(map->header.frame_id, "map");
  EXPECT_EQ(map->info.width, want.info.width);
  EXPECT_EQ(map->info.height, want.info.height);
  EXPECT_EQ(map->data, want.data);
  EXPECT_EQ(meta->width, want.info.width);
  map.reset();
  EXPECT_TRUE(out.UpdateMap(grid, stamp + ros::Duration(1.0), /*force=*/true));
  ASSERT_TRUE(SpinUntil([&] { return map != nullptr; }));
  EXPECT_EQ(map->header.stamp, stamp + ros::Duration(1.0));

  PoseEstimate e;
  e.mean = {1.0, 1.0, M_PI / 2};
  e.covariance = {0.01, 0, 0, 0, 0.02, 0, 0, 0, 0.003};
  out.UpdatePose(e, {1.0, 0.0, 0.0}, stamp);
  ASSERT_TRUE(SpinUntil([&] { return pose != nullptr; }));
  EXPECT_EQ(pose->header.frame_id, "map");
  EXPECT_DOUBLE_EQ(pose->pose.pose.position.x, 1.0);
  EXPECT_DOUBLE_EQ(pose->pose.covariance[35], 0.003);
  ASSERT_TRUE(SpinUntil([&] { return buffer.canTransform("map", "odom", ros::Time(0)); }));
  const fogslam_io::Pose2D m2o =
      ToPose2D(buffer.lookupTransform("map", "odom", ros::Time(0)).transform);
  EXPECT_NEAR(m2o.x, 1.0, 1e-9);
  EXPECT_NEAR(m2o.y, 0.0, 1e-9);
  EXPECT_NEAR(m2o.theta, M_PI / 2, 1e-9);

  ASSERT_TRUE(ros::service::call("/ros_io_test/out/save_map", trigger));
  EXPECT_TRUE(trigger.response.success) << trigger.response.message;
  fogslam_io::WriteMapPgmYaml(grid, dir / "direct");
  EXPECT_EQ(fogslam_test::ReadFile(dir / "saved.pgm"), fogslam_test::ReadFile(dir / "direct.pgm"));
  EXPECT_GT(fogslam_test::ReadFile(dir / "saved.bt").size(), 100u);
  EXPECT_NE(fogslam_test::ReadFile(dir / "saved.yaml").find("image: saved.pgm"), std::string::npos);
}

// A YAML config loaded onto the parameter server (rosparam, as roslaunch's <rosparam
// file=...> does) reaches the option structs; a bad value is named by its full name.
TEST(Params, FromTheParameterServer) {
  TempDir dir;
  std::ofstream(dir / "edge.yaml") << "map_frame: world\n"
                                      "policy: fogslam_offload/StaticCloud\n"
                                      "fogslam_offload:\n  StaticCloud:\n    node_limit: 1000\n"
                                      "filter:\n  resolution_m: 0.1\n  proposal: gmapping\n"
                                      "tier:\n  workers: [robot, cloud-1]\n  particles: 40\n";
  const auto r = fogslam_test::RunShell("rosparam load " + (dir / "edge.yaml") + " /edge_tier");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ros::NodeHandle pnh("/edge_tier");
  std::string where;
  const NodeOptions node = NodeOptionsFromParams(GetParamTree(pnh, "", &where), where);
  EXPECT_EQ(where, "/edge_tier");
  EXPECT_EQ(node.map_frame, "world");
  const auto filter = FilterOptionsFromParams(GetParamTree(pnh, "filter", &where), where);
  EXPECT_EQ(where, "/edge_tier/filter");
  EXPECT_DOUBLE_EQ(filter.resolution_m, 0.1);
  EXPECT_EQ(filter.proposal, fogslam_rbpf::ProposalMode::kGmapping);
  const auto solve = SolveOptionsFromParams(GetParamTree(pnh, node.policy, &where), where);
  EXPECT_EQ(where, "/edge_tier/fogslam_offload/StaticCloud");
  EXPECT_EQ(solve.node_limit, 1000);
  fogslam_tiers::TierConfig tier_defaults;
  tier_defaults.role = "edge";
  tier_defaults.worker_id = "edge";
  tier_defaults.url = "udpm://239.255.76.67:7667?ttl=0";
  tier_defaults.key = "0123456789abcdef";
  tier_defaults.out_dir = dir.path();
  const auto tier = TierConfigFromParams(GetParamTree(pnh, "tier", &where), where, tier_defaults);
  EXPECT_EQ(tier.workers, (std::vector<std::string>{"robot", "cloud-1"}));
  EXPECT_EQ(tier.particles, 40);
  // Nothing set under a namespace: the defaults.
  EXPECT_EQ(DumpFilterOptions(FilterOptionsFromParams(GetParamTree(pnh, "nothing", &where), where)),
            DumpFilterOptions(fogslam_rbpf::FilterOptions()));

  ros::param::set("/edge_tier/filter/resolution_m", -0.5);
  try {
    FilterOptionsFromParams(GetParamTree(pnh, "filter", &where), where);
    FAIL() << "a negative resolution must be refused";
  } catch (const ParamError& e) {
    EXPECT_NE(std::string(e.what()).find("/edge_tier/filter/resolution_m must be in"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace fogslam_ros
