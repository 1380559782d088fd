#include "fogslam_tiers/lcm_url.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>

#include <cstdlib>
#include <lcm/lcm-cpp.hpp>

namespace fogslam_tiers {

namespace {

constexpr const char* kTcpq = "tcpq://";
constexpr int kTcpqDefaultPort = 7700;

// "ADDRESS:PORT" of a tcpq URL (the part before any "?options"), split.
void SplitTcpq(const std::string& url, std::string* host, std::string* port) {
  std::string rest = url.substr(std::string(kTcpq).size());
  const auto q = rest.find('?');
  if (q != std::string::npos) rest.resize(q);
  const auto colon = rest.find(':');
  *host = rest.substr(0, colon);
  *port = colon == std::string::npos ? "" : rest.substr(colon + 1);
}

int PortOf(const std::string& port) { return port.empty() ? kTcpqDefaultPort : std::atoi(port.c_str()); }

}  // namespace

bool IsTcpqUrl(const std::string& url) { return url.rfind(kTcpq, 0) == 0; }

std::string CheckLcmUrl(const std::string& url) {
  if (!IsTcpqUrl(url)) return "";
  std::string host, port;
  SplitTcpq(url, &host, &port);
  in_addr addr{};
  if (host.empty() || inet_pton(AF_INET, host.c_str(), &addr) != 1) {
    return "LCM URL '" + url + "': tcpq:// takes an IPv4 address, got '" + host +
           "' (LCM's tcpq provider does not resolve host names and would connect to this "
           "host instead; resolve it first, e.g. with getent hosts)";
  }
  if (!port.empty()) {
    char* end = nullptr;
    const long p = std::strtol(port.c_str(), &end, 10);
    if (*end != '\0' || p < 1 || p > 65535) {
      return "LCM URL '" + url + "': the port must be a number in [1, 65535], got '" + port + "'";
    }
  }
  return "";
}

std::string CheckTcpqConnected(const std::string& url, lcm::LCM& lcm) {
  if (!IsTcpqUrl(url) || lcm.getFileno() >= 0) return "";
  std::string host, port;
  SplitTcpq(url, &host, &port);
  const std::string p = std::to_string(PortOf(port));
  return "LCM URL '" + url + "': cannot reach LCM's TCP service at " + host + ":" + p +
         " (no answer or connection refused); start it on that host: java -cp "
         "/usr/share/java/lcm.jar lcm.lcm.TCPService " + p;
}

void TuneTcpq(lcm::LCM& lcm, int* tuned_fd) {
  const int fd = lcm.getFileno();
  if (fd < 0) return;
  const int on = 1;
  if (fd != *tuned_fd) {
    setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &on, sizeof(on));
    *tuned_fd = fd;
  }
  setsockopt(fd, IPPROTO_TCP, TCP_QUICKACK, &on, sizeof(on));
}

}  // namespace fogslam_tiers
