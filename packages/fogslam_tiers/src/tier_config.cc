#include "fogslam_tiers/tier_config.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "fogslam_offload/policy.h"
#include "fogslam_tiers/key_file.h"

namespace fogslam_tiers {
namespace {

constexpr int kMaxRobots = 64;

std::string Trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  const size_t b = s.find_last_not_of(" \t\r");
  return s.substr(a, b - a + 1);
}

bool ParseDouble(const std::string& v, double* out) {
  try {
    size_t used = 0;
    *out = std::stod(v, &used);
    return used == v.size() && std::isfinite(*out);
  } catch (...) {
    return false;
  }
}

bool ParseInt(const std::string& v, int64_t* out) {
  try {
    size_t used = 0;
    *out = std::stoll(v, &used);
    return used == v.size();
  } catch (...) {
    return false;
  }
}

std::string Join(const std::vector<std::string>& v, const std::string& sep = ",") {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? sep : "") + v[i];
  return s;
}

}  // namespace

std::string RobotChannelPrefix(int robot_index) {
  return robot_index == 0 ? "" : "ROBOT" + std::to_string(robot_index) + "_";
}

TierConfig RobotPartConfig(const TierConfig& config, int robot_index) {
  TierConfig c = config;
  c.robots = 1;
  c.robot_index = robot_index;
  c.start_poses.clear();
  if (config.role == "edge") c.out_dir = config.out_dir + "/robot-" + std::to_string(robot_index);
  return c;
}

std::string ParseStartPoses(const std::string& text, std::vector<std::array<double, 3>>* poses) {
  poses->clear();
  std::stringstream all(text);
  std::string one;
  while (std::getline(all, one, ';')) {
    std::stringstream parts(one);
    std::string v;
    std::array<double, 3> pose{};
    int n = 0;
    while (std::getline(parts, v, ',')) {
      if (n == 3 || !ParseDouble(Trim(v), &pose[n]))
        return "robot " + std::to_string(poses->size() + 1) + "'s pose '" + Trim(one) +
               "' is not x,y,theta (three numbers)";
      ++n;
    }
    if (n != 3)
      return "robot " + std::to_string(poses->size() + 1) + "'s pose '" + Trim(one) +
             "' is not x,y,theta (three numbers)";
    poses->push_back(pose);
  }
  return "";
}

std::vector<std::string> TierConfig::Validate() const {
  std::vector<std::string> e;
  if (role != "robot" && role != "edge" && role != "cloud")
    e.push_back("role: must be robot, edge or cloud, got '" + role + "'");
  if (worker_id.empty()) e.push_back("worker_id: empty");
  for (char c : worker_id) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_')) {
      e.push_back("worker_id: only letters, digits, '-' and '_' (it names LCM channels), got '" +
                  worker_id + "'");
      break;
    }
  }
  if (edge_id.empty()) e.push_back("edge_id: empty");
  if (role == "edge" && worker_id != edge_id)
    e.push_back("worker_id: the edge's worker_id must equal edge_id ('" + edge_id + "')");
  if (url.empty()) e.push_back("url: empty LCM URL");
  if (!cloud_url.empty() && role != "edge")
    e.push_back("cloud_url: only the edge bridges links (a cloud's own link is its url)");
  if (!cloud_url.empty() && cloud_url != url && cloud_workers.empty())
    e.push_back("cloud_workers: list the worker ids on the cloud link");
  if (key.size() < kMinKeyLength) {
    e.push_back(key_file.empty()
                    ? "key_file: required (a file of mode 0600 holding the run's HMAC key)"
                    : "key: the HMAC key must have at least " + std::to_string(kMinKeyLength) +
                          " characters");
  }
  if (!(heartbeat_period_s > 0.0)) e.push_back("heartbeat_period_s: must be > 0");
  if (!(loss_timeout_s > heartbeat_period_s))
    e.push_back("loss_timeout_s: must be > heartbeat_period_s");
  if (!(retransmit_after_s > 0.0)) e.push_back("retransmit_after_s: must be > 0");
  if (max_attempts < 1) e.push_back("max_attempts: must be >= 1");
  if (!(drop_probability >= 0.0 && drop_probability < 1.0))
    e.push_back("drop_probability: must be in [0, 1)");
  if (threads < 1 || threads > 1024) e.push_back("threads: must be in [1, 1024]");
  if (seed < 0) e.push_back("seed: must be >= 0");
  if (role == "robot" && log.empty()) e.push_back("log: the robot needs a log to stream");
  if (max_scans < 0) e.push_back("max_scans: must be >= 0");
  if (particles < 1 || particles > 100000) e.push_back("particles: must be in [1, 100000]");
  const auto names = fogslam_offload::PolicyNames();
  if (std::find(names.begin(), names.end(), policy) == names.end())
    e.push_back("policy: must be a registered policy (" + Join(names, ", ") + "), got '" + policy +
                "'");
  if (role == "edge" && out_dir.empty()) e.push_back("out_dir: the edge writes the outputs there");
  if (role == "edge" && workers.empty()) e.push_back("workers: list the expected worker ids");
  if (!(join_wait_s >= 0.0)) e.push_back("join_wait_s: must be >= 0");
  if (!(robot_edge_mbps > 0.0)) e.push_back("robot_edge_mbps: must be > 0");
  if (!(edge_cloud_mbps > 0.0)) e.push_back("edge_cloud_mbps: must be > 0");
  if (!(exit_after_s >= 0.0)) e.push_back("exit_after_s: must be >= 0");
  if (robots < 1 || robots > kMaxRobots)
    e.push_back("robots: must be in [1, " + std::to_string(kMaxRobots) + "], got " +
                std::to_string(robots));
  if (role == "robot" && robots != 1)
    e.push_back("robots: a robot tier is one robot (give it robot_index), got " +
                std::to_string(robots));
  if (robot_index < 0 || robot_index > kMaxRobots)
    e.push_back("robot_index: must be in [0, " + std::to_string(kMaxRobots) + "], got " +
                std::to_string(robot_index));
  if (robots > 1 && robot_index != 0)
    e.push_back("robot_index: a tier serving " + std::to_string(robots) +
                " robots is every robot's (robot_index 0), got " + std::to_string(robot_index));
  if (!start_poses.empty()) {
    std::vector<std::array<double, 3>> poses;
    const std::string bad = ParseStartPoses(start_poses, &poses);
    if (!bad.empty())
      e.push_back("start_poses: " + bad);
    else if (static_cast<int>(poses.size()) != robots)
      e.push_back("start_poses: one pose per robot (" + std::to_string(robots) + "), got " +
                  std::to_string(poses.size()));
  }
  for (const auto& b : broker.Validate()) e.push_back(b);
  if (broker.min_particles > particles) {
    e.push_back("min_particles: must be <= particles (" + std::to_string(particles) + "), got " +
                std::to_string(broker.min_particles));
  }
  return e;
}

std::string LoadTierKey(TierConfig* c) {
  if (c->key_file.empty()) return "";  // Validate() names the missing key_file
  try {
    c->key = ReadKeyFile(c->key_file);
  } catch (const std::exception& e) {
    return std::string("key_file: ") + e.what();
  }
  return "";
}

TierConfig LoadTierConfig(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot read");
  TierConfig c;
  std::vector<std::string> errors;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line = line.substr(0, hash);
    line = Trim(line);
    if (line.empty()) continue;
    const size_t eq = line.find('=');
    const std::string where = path + ":" + std::to_string(lineno) + ": ";
    if (eq == std::string::npos) {
      errors.push_back(where + "expected 'key = value'");
      continue;
    }
    const std::string k = Trim(line.substr(0, eq)), v = Trim(line.substr(eq + 1));
    auto str = [&](std::string* out) { *out = v; };
    auto dbl = [&](double* out) {
      if (!ParseDouble(v, out)) errors.push_back(where + k + ": not a number: '" + v + "'");
    };
    auto i64 = [&](int64_t* out) {
      if (!ParseInt(v, out)) errors.push_back(where + k + ": not an integer: '" + v + "'");
    };
    auto flag = [&](bool* out) {
      if (v == "true" || v == "1")
        *out = true;
      else if (v == "false" || v == "0")
        *out = false;
      else
        errors.push_back(where + k + ": must be true or false, got '" + v + "'");
    };
    auto i32 = [&](int* out) {
      int64_t t = 0;
      if (!ParseInt(v, &t) || t < -2147483647 || t > 2147483647)
        errors.push_back(where + k + ": not an integer: '" + v + "'");
      else
        *out = static_cast<int>(t);
    };
    if (k == "role")
      str(&c.role);
    else if (k == "worker_id")
      str(&c.worker_id);
    else if (k == "edge_id")
      str(&c.edge_id);
    else if (k == "url")
      str(&c.url);
    else if (k == "key_file")
      str(&c.key_file);
    else if (k == "heartbeat_period_s")
      dbl(&c.heartbeat_period_s);
    else if (k == "loss_timeout_s")
      dbl(&c.loss_timeout_s);
    else if (k == "retransmit_after_s")
      dbl(&c.retransmit_after_s);
    else if (k == "max_attempts")
      i32(&c.max_attempts);
    else if (k == "drop_probability")
      dbl(&c.drop_probability);
    else if (k == "threads")
      i32(&c.threads);
    else if (k == "filter_config")
      str(&c.filter_config);
    else if (k == "seed")
      i64(&c.seed);
    else if (k == "log")
      str(&c.log);
    else if (k == "max_scans")
      i64(&c.max_scans);
    else if (k == "particles")
      i64(&c.particles);
    else if (k == "policy")
      str(&c.policy);
    else if (k == "out_dir")
      str(&c.out_dir);
    else if (k == "cloud_url")
      str(&c.cloud_url);
    else if (k == "workers" || k == "cloud_workers") {
      std::vector<std::string>* list = k == "workers" ? &c.workers : &c.cloud_workers;
      list->clear();
      std::stringstream ss(v);
      std::string w;
      while (std::getline(ss, w, ',')) {
        w = Trim(w);
        if (!w.empty()) list->push_back(w);
      }
    } else if (k == "join_wait_s")
      dbl(&c.join_wait_s);
    else if (k == "robot_edge_mbps")
      dbl(&c.robot_edge_mbps);
    else if (k == "edge_cloud_mbps")
      dbl(&c.edge_cloud_mbps);
    else if (k == "realtime")
      flag(&c.realtime);
    else if (k == "edge_async_step")
      flag(&c.edge_async_step);
    else if (k == "migrate_by_replay")
      flag(&c.migrate_by_replay);
    else if (k == "replay_recompute")
      flag(&c.replay_recompute);
    else if (k == "measure_full_map")
      flag(&c.measure_full_map);
    else if (k == "joint_decision")
      flag(&c.joint_decision);
    else if (k == "exit_after_s")
      dbl(&c.exit_after_s);
    else if (k == "robots")
      i32(&c.robots);
    else if (k == "robot_index")
      i32(&c.robot_index);
    else if (k == "start_poses")
      str(&c.start_poses);
    else if (const auto* f = fogslam_offload::FindBrokerOption(k)) {
      const std::string bad = fogslam_offload::SetBrokerOption(*f, v, &c.broker);
      if (!bad.empty()) errors.push_back(where + k + ": " + bad);
    } else
      errors.push_back(where + "unknown key '" + k + "'");
  }
  const std::string key_error = LoadTierKey(&c);
  if (!key_error.empty()) errors.push_back(path + ": " + key_error);
  for (const auto& e : c.Validate()) {
    // A key file that could not be read was named above; its empty key is not news.
    if (key_error.empty() || e.rfind("key:", 0) != 0) errors.push_back(path + ": " + e);
  }
  if (!errors.empty()) {
    std::string msg;
    for (const auto& e : errors) msg += (msg.empty() ? "" : "\n") + e;
    throw std::runtime_error(msg);
  }
  return c;
}

std::string TierConfigToText(const TierConfig& c) {
  std::ostringstream o;
  o.precision(17);
  o << "role = " << c.role << "\nworker_id = " << c.worker_id << "\nedge_id = " << c.edge_id
    << "\nurl = " << c.url << "\ncloud_url = " << c.cloud_url
    << "\ncloud_workers = " << Join(c.cloud_workers) << "\nkey_file = " << c.key_file
    << "\nheartbeat_period_s = " << c.heartbeat_period_s
    << "\nloss_timeout_s = " << c.loss_timeout_s
    << "\nretransmit_after_s = " << c.retransmit_after_s << "\nmax_attempts = " << c.max_attempts
    << "\ndrop_probability = " << c.drop_probability << "\nthreads = " << c.threads
    << "\nfilter_config = " << c.filter_config << "\nseed = " << c.seed << "\nlog = " << c.log
    << "\nmax_scans = " << c.max_scans << "\nrealtime = " << (c.realtime ? "true" : "false")
    << "\nparticles = " << c.particles << "\npolicy = " << c.policy << "\nout_dir = " << c.out_dir
    << "\nworkers = " << Join(c.workers) << "\njoin_wait_s = " << c.join_wait_s
    << "\nrobot_edge_mbps = " << c.robot_edge_mbps << "\nedge_cloud_mbps = " << c.edge_cloud_mbps
    << "\nmeasure_full_map = " << (c.measure_full_map ? "true" : "false")
    << "\nexit_after_s = " << c.exit_after_s
    << "\nedge_async_step = " << (c.edge_async_step ? "true" : "false")
    << "\nmigrate_by_replay = " << (c.migrate_by_replay ? "true" : "false")
    << "\nreplay_recompute = " << (c.replay_recompute ? "true" : "false")
    << "\nrobots = " << c.robots << "\nrobot_index = " << c.robot_index
    << "\njoint_decision = " << (c.joint_decision ? "true" : "false")
    << "\nstart_poses = " << c.start_poses << "\n";
  for (const auto& f : fogslam_offload::BrokerOptionFields())
    o << f.key << " = " << fogslam_offload::BrokerOptionText(f, c.broker) << "\n";
  return o.str();
}

}  // namespace fogslam_tiers
