#include "fogslam_tiers/tier_config.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>

#include "fogslam_offload/policy.h"
#include "test_key_file.h"
#include "test_util.h"

namespace fogslam_tiers {
namespace {

TierConfig Valid() {
  TierConfig c;
  c.role = "cloud";
  c.worker_id = "cloud-1";
  c.url = "udpm://239.255.76.67:7667?ttl=0";
  c.key = "0123456789abcdef";
  c.key_file = TestKeyFile(c.key);
  return c;
}

TEST(TierConfig, ValidConfigHasNoErrors) { EXPECT_TRUE(Valid().Validate().empty()); }

TEST(TierConfig, ValidateNamesEveryBadKey) {
  TierConfig c = Valid();
  c.role = "fog";
  c.key = "short";
  c.loss_timeout_s = 0.01;  // below the heartbeat period
  c.policy = "random";
  const auto e = c.Validate();
  ASSERT_EQ(e.size(), 4u);
  EXPECT_EQ(e[0].rfind("role:", 0), 0u) << e[0];
  EXPECT_EQ(e[1].rfind("key:", 0), 0u) << e[1];
  EXPECT_EQ(e[2].rfind("loss_timeout_s:", 0), 0u) << e[2];
  EXPECT_EQ(e[3].rfind("policy:", 0), 0u) << e[3];
}

TEST(TierConfig, MinParticlesAboveTheParticlesIsNamed) {
  TierConfig c = Valid();
  c.particles = 30;
  c.broker.min_particles = 30;
  EXPECT_TRUE(c.Validate().empty());
  c.broker.min_particles = 31;
  const auto e = c.Validate();
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0], "min_particles: must be <= particles (30), got 31");
}

TEST(TierConfig, PolicyIsLookedUpInTheRegistry) {
  TierConfig c = Valid();
  for (const char* name : {"ilp", "static_robot", "static_edge", "static_cloud"}) {
    c.policy = name;
    EXPECT_TRUE(c.Validate().empty()) << name;
  }
  c.policy = "Ilp";
  const auto e = c.Validate();
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0],
            "policy: must be a registered policy (ilp, static_cloud, static_edge, "
            "static_robot), got 'Ilp'");
  fogslam_offload::RegisterPolicy("tier_config_test_policy", [](const auto& o) {
    return fogslam_offload::CreatePolicy("ilp", o);
  });
  c.policy = "tier_config_test_policy";
  EXPECT_TRUE(c.Validate().empty());
}

TEST(TierConfig, RoleSpecificKeys) {
  TierConfig robot = Valid();
  robot.role = "robot";
  ASSERT_EQ(robot.Validate().size(), 1u);
  EXPECT_EQ(robot.Validate()[0].rfind("log:", 0), 0u);
  TierConfig edge = Valid();
  edge.role = "edge";
  const auto e = edge.Validate();  // worker_id != edge_id, no out_dir, no workers
  EXPECT_EQ(e.size(), 3u);
  TierConfig bad_id = Valid();
  bad_id.worker_id = "cloud 1";
  ASSERT_EQ(bad_id.Validate().size(), 1u);
  EXPECT_NE(bad_id.Validate()[0].find("worker_id"), std::string::npos);
}

TEST(TierConfig, TextRoundTrip) {
  fogslam_test::TempDir dir;
  TierConfig c = Valid();
  c.role = "edge";
  c.worker_id = c.edge_id = "edge";
  c.out_dir = "/tmp/x";
  c.workers = {"robot", "edge", "cloud-1", "cloud-2"};
  c.heartbeat_period_s = 0.05;
  c.drop_probability = 0.125;
  c.measure_full_map = false;
  std::ofstream(dir / "edge.conf") << TierConfigToText(c);
  const TierConfig back = LoadTierConfig(dir / "edge.conf");
  EXPECT_EQ(TierConfigToText(back), TierConfigToText(c));
  EXPECT_EQ(back.workers, c.workers);
  EXPECT_EQ(back.drop_probability, 0.125);
  EXPECT_FALSE(back.measure_full_map);
}

TEST(TierConfig, LoadNamesFileLineAndKey) {
  fogslam_test::TempDir dir;
  const std::string good = TierConfigToText(Valid());
  const int n = static_cast<int>(std::count(good.begin(), good.end(), '\n'));
  std::ofstream(dir / "bad.conf") << good << "colour = blue\n"
                                  << "threads = many\nno equals sign\n";
  const auto at = [&](int k) { return "bad.conf:" + std::to_string(n + k) + ": "; };
  try {
    LoadTierConfig(dir / "bad.conf");
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(at(1) + "unknown key 'colour'"), std::string::npos) << what;
    EXPECT_NE(what.find(at(2) + "threads: not an integer: 'many'"), std::string::npos) << what;
    EXPECT_NE(what.find(at(3) + "expected 'key = value'"), std::string::npos) << what;
  }
  EXPECT_THROW(LoadTierConfig(dir / "missing.conf"), std::runtime_error);
}

// The key comes from a file the user alone can read; a config names the file.
TEST(KeyFile, WrittenMode0600AndReadBack) {
  fogslam_test::TempDir dir;
  const std::string path = dir / "key";
  const mode_t old_umask = umask(0);  // WriteKeyFile sets 0600 whatever the umask
  WriteKeyFile(path, "0123456789abcdef0123");
  umask(old_umask);
  struct stat st {};
  ASSERT_EQ(stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0600u);
  EXPECT_EQ(st.st_uid, geteuid());
  EXPECT_EQ(ReadKeyFile(path), "0123456789abcdef0123");
  WriteKeyFile(path, "another-key-of-20-chars");  // replaces it
  EXPECT_EQ(ReadKeyFile(path), "another-key-of-20-chars");
  ASSERT_EQ(chmod(path.c_str(), 0400), 0);
  EXPECT_EQ(ReadKeyFile(path), "another-key-of-20-chars");
}

std::string KeyFileError(const std::string& path) {
  try {
    ReadKeyFile(path);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  ADD_FAILURE() << "no error for " << path;
  return "";
}

TEST(KeyFile, RefusedUnlessPrivateRegularAndOwned) {
  fogslam_test::TempDir dir;
  const std::string path = dir / "key";
  WriteKeyFile(path, "0123456789abcdef");
  for (const mode_t mode : {0644, 0640, 0604, 0660}) {
    ASSERT_EQ(chmod(path.c_str(), mode), 0);
    const std::string e = KeyFileError(path);
    EXPECT_EQ(e.rfind(path + ": key file has mode ", 0), 0u) << e;
    EXPECT_NE(e.find("chmod 600"), std::string::npos) << e;
  }
  ASSERT_EQ(chmod(path.c_str(), 0600), 0);
  ASSERT_EQ(symlink(path.c_str(), (dir / "link").c_str()), 0);
  EXPECT_NE(KeyFileError(dir / "link").find("symbolic link"), std::string::npos);
  EXPECT_NE(KeyFileError(dir.path()).find("not a regular file"), std::string::npos);
  EXPECT_NE(KeyFileError(dir / "missing").find("cannot open key file"), std::string::npos);
  std::ofstream(dir / "short") << "short\n";
  ASSERT_EQ(chmod((dir / "short").c_str(), 0600), 0);
  EXPECT_NE(KeyFileError(dir / "short").find("at least 16 characters, got 5"), std::string::npos);
  if (geteuid() == 0) {  // as root, give the file away to check the owner test
    ASSERT_EQ(chown(path.c_str(), 65534, 65534), 0);
    EXPECT_NE(KeyFileError(path).find("owned by uid 65534, not by this user (uid 0)"),
              std::string::npos);
  }
}

TEST(KeyFile, ConfigNamesTheKeyFileAndNeverTheKey) {
  fogslam_test::TempDir dir;
  TierConfig c = Valid();
  c.key = "a-secret-that-stays-out-of-configs";
  c.key_file = dir / "key";
  WriteKeyFile(c.key_file, c.key);
  const std::string text = TierConfigToText(c);
  EXPECT_EQ(text.find(c.key), std::string::npos) << text;
  EXPECT_NE(text.find("key_file = " + c.key_file + "\n"), std::string::npos) << text;
  std::ofstream(dir / "c.conf") << text;
  EXPECT_EQ(LoadTierConfig(dir / "c.conf").key, c.key);
  ASSERT_EQ(chmod(c.key_file.c_str(), 0644), 0);
  try {
    LoadTierConfig(dir / "c.conf");
    ADD_FAILURE() << "a world-readable key file was accepted";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("c.conf: key_file: " + c.key_file + ": key file has mode 0644"),
              std::string::npos)
        << what;
    EXPECT_EQ(what.find("key: the HMAC key"), std::string::npos) << what;
  }
  TierConfig none = Valid();
  none.key.clear();
  none.key_file.clear();
  const auto e = none.Validate();
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].rfind("key_file: required", 0), 0u) << e[0];
}

TEST(TierConfig, BrokerInputsAreKeysWithTheOldDefaults) {
  const TierConfig d;
  EXPECT_EQ(d.broker.prior_robot_particle_s, 0.004);
  EXPECT_EQ(d.broker.prior_edge_particle_s, 0.002);
  EXPECT_EQ(d.broker.prior_cloud_particle_s, 0.001);
  EXPECT_EQ(d.broker.rho, 0.01);
  EXPECT_EQ(d.broker.deadline_s, 1e6);  // Tres, also the miss count's: one key
  EXPECT_EQ(d.broker.migration_bytes_prior, 20000.0);
  fogslam_test::TempDir dir;
  std::ofstream(dir / "edge.conf") << TierConfigToText(Valid()) << "edge_usd_per_cpu_s = 0.25\n"
                                   << "prior_cloud_particle_s = 0.0125\nbroker_rho = 7\n"
                                   << "broker_deadline_s = 0.5\nscan_bytes = 1234\n";
  const TierConfig c = LoadTierConfig(dir / "edge.conf");
  EXPECT_EQ(c.broker.edge_usd_per_cpu_s, 0.25);
  EXPECT_EQ(c.broker.prior_cloud_particle_s, 0.0125);
  EXPECT_EQ(c.broker.rho, 7.0);
  EXPECT_EQ(c.broker.deadline_s, 0.5);
  EXPECT_EQ(c.broker.scan_bytes, 1234.0);
  EXPECT_EQ(TierConfigToText(LoadTierConfig(dir / "edge.conf")), TierConfigToText(c));
  TierConfig bad = Valid();
  bad.broker.prior_edge_particle_s = 0.0;
  bad.broker.cloud_usd_per_cpu_s = -1.0;
  const auto e = bad.Validate();
  ASSERT_EQ(e.size(), 2u);
  EXPECT_EQ(e[0].rfind("prior_edge_particle_s: must be > 0", 0), 0u) << e[0];
  EXPECT_EQ(e[1].rfind("cloud_usd_per_cpu_s: must be >= 0", 0), 0u) << e[1];
  std::ofstream(dir / "bad.conf") << TierConfigToText(Valid()) << "broker_rho = fast\n";
  try {
    LoadTierConfig(dir / "bad.conf");
    FAIL() << "no error";
  } catch (const std::runtime_error& ex) {
    EXPECT_NE(std::string(ex.what()).find("broker_rho: not a number: 'fast'"), std::string::npos)
        << ex.what();
  }
}

TEST(TierConfig, MigrationAndDriftKeys) {
  const TierConfig d;
  EXPECT_EQ(d.broker.drift_fraction, 0.2);
  EXPECT_TRUE(d.edge_async_step);
  EXPECT_FALSE(d.replay_recompute);
  fogslam_test::TempDir dir;
  std::ofstream(dir / "edge.conf") << TierConfigToText(Valid()) << "broker_drift_fraction = 0.3\n"
                                   << "edge_async_step = false\n";
  const TierConfig c = LoadTierConfig(dir / "edge.conf");
  EXPECT_FALSE(c.edge_async_step);
  EXPECT_EQ(c.broker.drift_fraction, 0.3);
  EXPECT_EQ(TierConfigToText(LoadTierConfig(dir / "edge.conf")), TierConfigToText(c));
  TierConfig bad = Valid();
  bad.broker.drift_fraction = 0.0;
  const auto e = bad.Validate();
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].rfind("broker_drift_fraction: must be in (0, 1000000)", 0), 0u) << e[0];
  // A key the broker no longer has is an error naming it.
  std::ofstream(dir / "old.conf") << TierConfigToText(Valid()) << "broker_split_min_gain = 0.05\n";
  EXPECT_THROW(LoadTierConfig(dir / "old.conf"), std::runtime_error);
}

}  // namespace
}  // namespace fogslam_tiers

namespace fogslam_tiers {
namespace {

TEST(TierConfig, SeveralRobotsKeys) {
  TierConfig c = Valid();
  c.robots = 2;
  c.start_poses = "0,0,0; 1.5,-2,3.14";
  EXPECT_TRUE(c.Validate().empty());
  std::vector<std::array<double, 3>> poses;
  EXPECT_EQ(ParseStartPoses(c.start_poses, &poses), "");
  ASSERT_EQ(poses.size(), 2u);
  EXPECT_DOUBLE_EQ(poses[1][1], -2.0);
  c.start_poses = "0,0,0";
  ASSERT_EQ(c.Validate().size(), 1u);
  EXPECT_EQ(c.Validate()[0].rfind("start_poses: one pose per robot", 0), 0u) << c.Validate()[0];
  c.start_poses = "0,0,0;1,x,2";
  EXPECT_NE(c.Validate().at(0).find("robot 2's pose"), std::string::npos) << c.Validate()[0];
  c.start_poses.clear();
  c.robot_index = 1;  // a tier serving both robots is neither's
  EXPECT_EQ(c.Validate().at(0).rfind("robot_index:", 0), 0u);
  c = Valid();
  c.role = "robot";
  c.log = "a.clf";
  c.robots = 2;
  EXPECT_EQ(c.Validate().at(0).rfind("robots:", 0), 0u);
  c.robots = 65;
  EXPECT_EQ(c.Validate().at(0).rfind("robots:", 0), 0u);
  // Robot i's part of an edge serving both: its own channels and outputs.
  c = Valid();
  c.role = "edge";
  c.worker_id = c.edge_id;
  c.out_dir = "out";
  c.workers = {"robot", "edge"};
  c.robots = 2;
  c.start_poses = "0,0,0;1,1,1";
  const TierConfig part = RobotPartConfig(c, 2);
  EXPECT_EQ(part.robots, 1);
  EXPECT_EQ(part.robot_index, 2);
  EXPECT_EQ(part.out_dir, "out/robot-2");
  EXPECT_EQ(part.start_poses, "");
  EXPECT_EQ(RobotChannelPrefix(0), "");
  EXPECT_EQ(RobotChannelPrefix(2), "ROBOT2_");
  // The keys round-trip through the text format.
  const std::string path = fogslam_test::TempDir().path() + ".conf";
  std::ofstream(path) << TierConfigToText(c);
  const TierConfig back = LoadTierConfig(path);
  EXPECT_EQ(back.robots, 2);
  EXPECT_EQ(back.start_poses, c.start_poses);
  EXPECT_TRUE(back.joint_decision);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace fogslam_tiers
