// SecureLcm over LCM's TCP provider (tcpq://), relayed by LCM's own TCP service (the Java
// lcm.lcm.TCPService of the Debian package, started here on loopback inside a private
// network namespace): the same HMAC checks and acknowledged resends as on udpm, and a
// clear error for a tcpq URL LCM would accept silently (a host name, an unreachable
// service).
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <arpa/inet.h>
#include <chrono>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>

#include "fogslam/scan_t.hpp"
#include "fogslam/step_result_t.hpp"
#include "fogslam_tiers/lcm_url.h"
#include "fogslam_tiers/secure_lcm.h"

namespace fogslam_tiers {
namespace {

constexpr int kPort = 7731;
constexpr int kClosedPort = 7732;  // nothing listens there
const std::string kUrl = "tcpq://127.0.0.1:" + std::to_string(kPort);

bool Accepts(int port) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_port = htons(static_cast<uint16_t>(port));
  sa.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const bool ok = connect(fd, reinterpret_cast<sockaddr*>(&sa), sizeof(sa)) == 0;
  close(fd);
  return ok;
}

// LCM's TCP service as a child process for the whole suite.
class TcpService : public ::testing::Environment {
 public:
  void SetUp() override {
    ASSERT_FALSE(Accepts(kPort)) << "port " << kPort << " is taken (run in a private netns)";
    pid_ = fork();
    ASSERT_GE(pid_, 0);
    if (pid_ == 0) {
      const std::string port = std::to_string(kPort);
      // Its once-a-second rate line is of no use here.
      freopen("/dev/null", "w", stdout);
      execlp("java", "java", "-cp", "/usr/share/java/lcm.jar", "lcm.lcm.TCPService",
             port.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (!Accepts(kPort) && std::chrono::steady_clock::now() < end) {
      int status = 0;
      ASSERT_EQ(waitpid(pid_, &status, WNOHANG), 0) << "LCM's TCPService exited (java or "
                                                       "/usr/share/java/lcm.jar missing?)";
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    ASSERT_TRUE(Accepts(kPort)) << "LCM's TCPService did not listen on " << kPort << " in 60 s";
  }
  void TearDown() override {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }

 private:
  pid_t pid_ = -1;
};
::testing::Environment* const kService = ::testing::AddGlobalTestEnvironment(new TcpService);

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

template <typename Done>
bool PumpUntil(SecureLcm& a, SecureLcm& b, Done done, double seconds = 10.0) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (!done() && std::chrono::steady_clock::now() < end) {
    a.Handle(5);
    b.Handle(5);
  }
  return done();
}

// A subscription reaches the service on its own connection, so a message sent at once
// may overtake it: unreliable messages are sent until one is heard.
template <typename Send, typename Done>
bool SendUntil(SecureLcm& a, SecureLcm& b, Send send, Done done) {
  for (int i = 0; i < 100 && !done(); ++i) {
    send();
    PumpUntil(a, b, done, 0.05);
  }
  return done();
}

TEST(SecureLcmTcpq, AuthenticMessagesArriveForeignOnesAreRejected) {
  SecureLcm robot(Options("robot"));
  SecureLcm edge(Options("edge"));
  std::vector<int64_t> received;
  edge.Subscribe<fogslam::scan_t>("SCAN", [&](const fogslam::scan_t& s) { received.push_back(s.step); });
  auto scan = Scan(1);
  ASSERT_TRUE(SendUntil(robot, edge, [&] { robot.Publish("SCAN", &scan); },
                        [&] { return !received.empty(); }));
  EXPECT_EQ(received.front(), 1);
  EXPECT_EQ(edge.rejected().Total(), 0);

  SecureLcm intruder(Options("robot", "other-key"));
  auto forged = Scan(2);
  ASSERT_TRUE(SendUntil(intruder, edge, [&] { intruder.Publish("SCAN", &forged); },
                        [&] { return edge.rejected().bad_hmac >= 1; }));
  for (int64_t step : received) EXPECT_EQ(step, 1);  // the forged scan never reached it
}

TEST(SecureLcmTcpq, ReliableMessagesArriveOnceDespiteLoss) {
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
  ASSERT_TRUE(PumpUntil(edge, cloud, [&] { return edge.pending_reliable() == 0; }, 30.0));
  EXPECT_EQ(gave_up, 0);
  ASSERT_EQ(got.size(), static_cast<size_t>(kMessages));
  for (int i = 0; i < kMessages; ++i) EXPECT_EQ(got.count(i), 1u) << i;
  EXPECT_GT(cloud.rejected().injected_drops, 0);
  EXPECT_GT(edge.retransmissions(), 0);
}

TEST(SecureLcmTcpq, AHostNameIsRefusedByName) {
  EXPECT_EQ(CheckLcmUrl(kUrl), "");
  EXPECT_EQ(CheckLcmUrl("udpm://239.255.76.67:7667?ttl=0"), "");
  SecureLcmOptions o = Options("edge");
  o.url = "tcpq://cloud.example:7700";
  const std::string e = o.Validate();
  EXPECT_NE(e.find("url: LCM URL 'tcpq://cloud.example:7700': tcpq:// takes an IPv4 address, "
                   "got 'cloud.example'"),
            std::string::npos)
      << e;
  EXPECT_THROW(SecureLcm bad(o), std::invalid_argument);
  o = Options("edge");
  o.url = "tcpq://127.0.0.1:99999";
  EXPECT_NE(o.Validate().find("the port must be a number in [1, 65535], got '99999'"),
            std::string::npos);
  o = Options("edge");
  o.far_url = "tcpq://:7700";
  o.far_senders = {"cloud"};
  EXPECT_NE(o.Validate().find("far_url: LCM URL 'tcpq://:7700'"), std::string::npos);
}

TEST(SecureLcmTcpq, AnUnreachableServiceIsAnErrorNamingIt) {
  SecureLcmOptions o = Options("edge");
  o.url = "tcpq://127.0.0.1:" + std::to_string(kClosedPort);
  try {
    SecureLcm bad(o);
    FAIL() << "opened a tcpq URL with no service behind it";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("cannot reach LCM's TCP service at 127.0.0.1:" + std::to_string(kClosedPort)),
              std::string::npos)
        << what;
    EXPECT_NE(what.find("java -cp /usr/share/java/lcm.jar lcm.lcm.TCPService " +
                        std::to_string(kClosedPort)),
              std::string::npos)
        << what;
  }
  // The same for the second bus (the edge's cloud_url).
  o = Options("edge");
  o.url = "udpm://239.255.76.67:7667?ttl=0";
  o.far_url = "tcpq://127.0.0.1:" + std::to_string(kClosedPort);
  o.far_senders = {"cloud"};
  EXPECT_THROW(SecureLcm bad(o), std::runtime_error);
}

}  // namespace
}  // namespace fogslam_tiers
