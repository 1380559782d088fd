#ifndef FOGSLAM_TIERS_LCM_URL_H_
#define FOGSLAM_TIERS_LCM_URL_H_

#include <string>

namespace lcm {
class LCM;
}

namespace fogslam_tiers {

// Checks an LCM URL before it is opened; "" when usable, else one message naming the URL
// and what is wrong. LCM's TCP provider (tcpq://ADDRESS:PORT, relayed by LCM's TCP
// service) is checked strictly, because LCM 1.3.1 accepts a bad one silently:
// * the host must be an IPv4 address: tcpq does not resolve host names (it connects to
//   0.0.0.0, i.e. this host, instead);
// * the port, when given, must be in [1, 65535] (absent: LCM's 7700).
// Other providers are left to LCM itself.
std::string CheckLcmUrl(const std::string& url);

// Whether `url` names LCM's TCP provider.
bool IsTcpqUrl(const std::string& url);

// After lcm::LCM(url): LCM's tcpq provider opens even when its TCP service cannot be
// reached (it only prints to stderr and retries on the next publish). Returns "" when the
// instance is connected (or `url` is not tcpq), else a message naming the address and how
// to start the service there.
std::string CheckTcpqConnected(const std::string& url, lcm::LCM& lcm);

// Why: LCM's tcpq provider writes a message as five small send()s and LCM's TCP service
// relays it in four writes; with Nagle's algorithm every write after the first waits for
// the peer's delayed acknowledgement (up to 40 ms on Linux), once per message and hop.
// This sets TCP_NODELAY on the instance's socket (again after LCM reconnected on a new
// one: `tuned_fd` remembers the socket done) and asks for quick acknowledgements of what
// arrives next (TCP_QUICKACK does not stick, so call it before every wait). Only for an
// instance opened on a tcpq URL; nothing while it is not connected.
void TuneTcpq(lcm::LCM& lcm, int* tuned_fd);

}  // namespace fogslam_tiers

#endif  // FOGSLAM_TIERS_LCM_URL_H_
