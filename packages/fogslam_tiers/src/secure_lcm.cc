#include "fogslam_tiers/secure_lcm.h"

#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/hmac.h>
#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <stdexcept>

#include "fogslam_tiers/lcm_url.h"

namespace fogslam_tiers {
namespace {

// Seen sequence numbers remembered per (channel, sender) above the floor.
constexpr size_t kSeenWindow = 4096;
// A jump this large (1 s of the wall clock) marks a sender's new incarnation: one
// incarnation sends far fewer than a million messages between two a receiver hears.
constexpr int64_t kIncarnationGap = 1000000;
// How far below the newest number of a new incarnation its messages still pass.
constexpr int64_t kReorderSpan = 100000;

}  // namespace

MessageAuthenticator::MessageAuthenticator(std::string key) : key_(std::move(key)) {
  if (key_.empty()) throw std::invalid_argument("HMAC key is empty (set 'key' in the tier config)");
}

std::array<uint8_t, 32> MessageAuthenticator::Compute(const std::string& channel,
                                                      const uint8_t* bytes, size_t size) const {
  // HMAC(key, len(channel) || channel || bytes): the length prefix keeps the split
  // between channel and payload unambiguous.
  std::vector<uint8_t> data;
  data.reserve(4 + channel.size() + size);
  const uint32_t n = static_cast<uint32_t>(channel.size());
  for (int i = 0; i < 4; ++i) data.push_back(static_cast<uint8_t>(n >> (8 * i)));
  data.insert(data.end(), channel.begin(), channel.end());
  data.insert(data.end(), bytes, bytes + size);
  std::array<uint8_t, 32> mac{};
  unsigned int len = 0;
  if (HMAC(EVP_sha256(), key_.data(), static_cast<int>(key_.size()), data.data(), data.size(),
           mac.data(), &len) == nullptr ||
      len != mac.size()) {
    throw std::runtime_error("HMAC-SHA256 failed (OpenSSL)");
  }
  return mac;
}

bool MessageAuthenticator::VerifyEncoded(const std::string& channel, const uint8_t* bytes,
                                         size_t size) const {
  if (size < 32) return false;
  std::vector<uint8_t> copy(bytes, bytes + size);
  std::memset(copy.data() + size - 32, 0, 32);
  const auto mac = Compute(channel, copy.data(), copy.size());
  return ConstantTimeEqual(mac.data(), bytes + size - 32, mac.size());
}

bool MessageAuthenticator::ConstantTimeEqual(const uint8_t* a, const uint8_t* b, size_t n) {
  return CRYPTO_memcmp(a, b, n) == 0;
}

std::string SecureLcmOptions::Validate() const {
  if (url.empty()) return "url: empty LCM URL";
  if (std::string e = CheckLcmUrl(url); !e.empty()) return "url: " + e;
  if (std::string e = CheckLcmUrl(far_url); !e.empty()) return "far_url: " + e;
  if (sender.empty()) return "sender: empty worker id";
  if (key.empty()) return "key: empty HMAC key";
  if (!(retransmit_after_s > 0.0) || !std::isfinite(retransmit_after_s))
    return "retransmit_after_s: must be a positive number of seconds, got " +
           std::to_string(retransmit_after_s);
  if (max_attempts < 1) return "max_attempts: must be >= 1, got " + std::to_string(max_attempts);
  if (!(drop_probability >= 0.0 && drop_probability < 1.0))
    return "drop_probability: must be in [0, 1), got " + std::to_string(drop_probability);
  for (const char c : channel_prefix)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_')
      return "channel_prefix: '" + channel_prefix + "' has a character other than a letter, a "
             "digit or '_'";
  if (far_url.empty() && !far_senders.empty())
    return "far_senders: given without far_url (the bus they live on)";
  if (!far_url.empty()) {
    if (far_url == url) return "far_url: the same bus as url ('" + url + "')";
    if (far_senders.empty()) return "far_senders: empty (who lives on far_url?)";
    for (const auto& s : far_senders) {
      if (s.empty()) return "far_senders: an empty worker id";
      if (s == sender) return "far_senders: '" + s + "' is this instance's own sender id";
    }
  }
  return "";
}

namespace {
const SecureLcmOptions& Checked(const SecureLcmOptions& o) {
  const std::string error = o.Validate();
  if (!error.empty()) throw std::invalid_argument("secure LCM options: " + error);
  return o;
}
}  // namespace

SecureLcm::SecureLcm(const SecureLcmOptions& options)
    : options_(Checked(options)),
      auth_(options.key),
      lcm_(options.url),
      seq_(std::chrono::duration_cast<std::chrono::microseconds>(
               std::chrono::system_clock::now().time_since_epoch())
               .count()),
      drop_rng_(options.drop_seed) {
  if (!lcm_.good()) throw std::runtime_error("cannot open LCM at '" + options.url + "'");
  if (std::string e = CheckTcpqConnected(options.url, lcm_); !e.empty()) {
    throw std::runtime_error(e);
  }
  tcpq_ = IsTcpqUrl(options.url);
  if (tcpq_) TuneTcpq(lcm_, &tuned_fd_);
  if (!options.far_url.empty()) {
    far_ = std::make_unique<lcm::LCM>(options.far_url);
    if (!far_->good()) throw std::runtime_error("cannot open LCM at '" + options.far_url + "'");
    if (std::string e = CheckTcpqConnected(options.far_url, *far_); !e.empty()) {
      throw std::runtime_error(e);
    }
    far_tcpq_ = IsTcpqUrl(options.far_url);
    if (far_tcpq_) TuneTcpq(*far_, &far_tuned_fd_);
  }
  if (options.receive == ReceiveMode::kSubscriptionsAndAcks)
    Subscribe<fogslam::ack_t>(kAckChannel, [this](const fogslam::ack_t& ack) { OnAck(ack); });
}

void SecureLcm::RequireReceiving(const char* what) const {
  if (options_.receive == ReceiveMode::kPublishOnly)
    throw std::logic_error(std::string("SecureLcm ") + options_.sender + ": " + what +
                           " on a publish-only instance");
}

double SecureLcm::Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

bool SecureLcm::HasFingerprint(const uint8_t* bytes, uint64_t hash) {
  uint64_t got = 0;
  for (int i = 0; i < 8; ++i) got = got << 8 | bytes[i];
  return got == hash;
}

std::string MessageSender(const lcm::ReceiveBuffer* rb) {
  const auto* d = static_cast<const uint8_t*>(rb->data);
  if (rb->data_size < 21) return "";
  const uint32_t len = (uint32_t{d[16]} << 24) | (uint32_t{d[17]} << 16) |
                       (uint32_t{d[18]} << 8) | uint32_t{d[19]};
  if (len < 1 || 20u + len > rb->data_size) return "";
  return std::string(reinterpret_cast<const char*>(d) + 20, len - 1);
}

void SecureLcm::OnRawNear(const lcm::ReceiveBuffer* rbuf, const std::string& channel,
                          Subscription* sub) {
  sub->owner->OnRaw(rbuf, channel, sub, false);
}

void SecureLcm::OnRawFar(const lcm::ReceiveBuffer* rbuf, const std::string& channel,
                         Subscription* sub) {
  sub->owner->OnRaw(rbuf, channel, sub, true);
}

bool SecureLcm::IsFar(const std::string& sender) const {
  if (!far_) return false;
  for (const auto& s : options_.far_senders)
    if (s == sender) return true;
  return false;
}

void SecureLcm::OnRaw(const lcm::ReceiveBuffer* rbuf, const std::string& channel,
                      Subscription* sub, bool far) {
  // With two buses, a sender is heard only on its own: the other's copy was relayed.
  // A message whose sender cannot be read is let through, to be counted as undecodable.
  if (far_) {
    const std::string sender = MessageSender(rbuf);
    if (!sender.empty() && IsFar(sender) != far) {
      // On the far bus this instance's own messages come back too (multicast loopback).
      if (sender != options_.sender) ++relayed_copies_dropped_;
      return;
    }
  }
  if (options_.drop_probability > 0.0 && drop_dist_(drop_rng_) < options_.drop_probability) {
    ++rejected_.injected_drops;
    return;
  }
  sub->dispatch(sub, rbuf, channel, false);
}

bool SecureLcm::SubscribedHere(const std::string& channel) const {
  for (const auto& sub : subscriptions_)
    if (sub->channel == channel) return true;
  return false;
}

int SecureLcm::DispatchLocal() {
  int handled = 0;
  while (!local_.empty()) {
    const std::pair<std::string, std::vector<uint8_t>> m = std::move(local_.front());
    local_.pop_front();
    lcm::ReceiveBuffer rbuf{};
    rbuf.data = const_cast<uint8_t*>(m.second.data());
    rbuf.data_size = static_cast<uint32_t>(m.second.size());
    rbuf.recv_utime = std::chrono::duration_cast<std::chrono::microseconds>(
                          std::chrono::system_clock::now().time_since_epoch())
                          .count();
    // By index: a handler may subscribe (and so grow the vector).
    for (size_t i = 0; i < subscriptions_.size(); ++i) {
      Subscription* sub = subscriptions_[i].get();
      if (sub->channel == m.first) sub->dispatch(sub, &rbuf, Wire(m.first), true);
    }
    ++handled;
  }
  return handled;
}

void SecureLcm::PublishBytes(const std::string& channel, const std::vector<uint8_t>& bytes,
                             bool far) {
  const std::string wire = Wire(channel);
  if (far) {
    if (far_->publish(wire, bytes.data(), static_cast<unsigned int>(bytes.size())) != 0) {
      ++far_publish_failures_;  // the link is down: lost, like a dropped packet
      return;
    }
  } else if (lcm_.publish(wire, bytes.data(), static_cast<unsigned int>(bytes.size())) != 0) {
    throw std::runtime_error("LCM publish failed on channel " + wire + " ('" + options_.url +
                             "')");
  }
  bytes_sent_[channel] += static_cast<int64_t>(bytes.size());
}

bool SecureLcm::Admit(const std::string& channel, const std::string& sender, int64_t seq) {
  SeenWindow& w = seen_[{channel, sender}];
  if (seq <= w.floor || w.recent.count(seq) > 0) {
    ++rejected_.replayed;
    return false;
  }
  if (w.max_seen > 0 && seq > w.max_seen + kIncarnationGap) {
    // A new incarnation: nothing of the previous one is admitted any more.
    w.floor = std::max(w.floor, seq - kReorderSpan);
    w.recent.erase(w.recent.begin(), w.recent.upper_bound(w.floor));
  }
  w.max_seen = std::max(w.max_seen, seq);
  w.recent[seq] = true;
  if (w.recent.size() > kSeenWindow) {
    w.floor = w.recent.begin()->first;
    w.recent.erase(w.recent.begin());
  }
  return true;
}

int64_t SecureLcm::Acknowledge(const std::string& sender, int64_t seq) {
  fogslam::ack_t ack{};
  ack.acked_sender = sender;
  ack.acked_seq = seq;
  ack.ok = true;
  Stamp(Wire(kAckChannel), &ack);
  const std::vector<uint8_t> bytes = MessageAuthenticator::EncodeMessage(ack);
  PublishBytes(kAckChannel, bytes, IsFar(sender));
  return static_cast<int64_t>(bytes.size());
}

void SecureLcm::OnAck(const fogslam::ack_t& ack) {
  if (ack.acked_sender != options_.sender) return;
  auto it = pending_.find(ack.acked_seq);
  if (it != pending_.end() && it->second.receiver == ack.sender) pending_.erase(it);
}

void SecureLcm::ServiceRetransmissions() {
  const double now = Now();
  for (auto it = pending_.begin(); it != pending_.end();) {
    Pending& p = it->second;
    // Back off: wait retransmit_after_s, then twice, four times... (at most 8x) as
    // attempts go unanswered, so a congested link is not flooded with copies.
    const double wait = options_.retransmit_after_s * (1 << std::min(p.attempts - 1, 3));
    if (now - p.last_sent_s < wait) {
      ++it;
      continue;
    }
    if (p.attempts >= options_.max_attempts) {
      auto give_up = std::move(p.on_give_up);
      it = pending_.erase(it);
      if (give_up) give_up();
      continue;
    }
    PublishBytes(p.channel, p.bytes, p.far);
    p.last_sent_s = now;
    ++p.attempts;
    ++retransmissions_;
    ++it;
  }
}

int SecureLcm::Drain(lcm::LCM* lcm) {
  // handleTimeout dispatches one message per call: drain what is queued, so a burst
  // does not overflow LCM's receive buffer while we wait.
  int handled = 0;
  int r = lcm->handleTimeout(0);
  while (r > 0) {
    ++handled;
    handled += DispatchLocal();  // what the handlers just sent to themselves
    r = lcm->handleTimeout(0);
  }
  return r < 0 ? -1 : handled;
}

int SecureLcm::Handle(int timeout_ms) { return Handle(timeout_ms, -1); }

int SecureLcm::Handle(int timeout_ms, int wake_fd) {
  // (getFileno would make LCM open the receive side a publish-only instance does without.)
  RequireReceiving("Handle");
  const int64_t authentic_before = authentic_;
  // In-process messages first: they are already here, so LCM is not waited on.
  int handled = DispatchLocal();
  const double deadline = Now() + 1e-3 * std::max(0, timeout_ms);
  // Each time: LCM's TCP provider opens a new socket when it reconnects.
  if (tcpq_) TuneTcpq(lcm_, &tuned_fd_);
  if (far_ && far_tcpq_) TuneTcpq(*far_, &far_tuned_fd_);
  struct pollfd fds[3];
  nfds_t n = 0;
  fds[n++] = {lcm_.getFileno(), POLLIN, 0};
  const nfds_t far_at = n;
  if (far_) fds[n++] = {far_->getFileno(), POLLIN, 0};
  const nfds_t wake_at = n;
  if (wake_fd >= 0) fds[n++] = {wake_fd, POLLIN, 0};
  bool error = false;
  // Waits on until an authentic message arrives, the wake fd fires or the time is up:
  // rejected traffic (a flood of forged messages) is drained as it comes but does not
  // end the wait, so it does not make the caller's loop go round once per datagram.
  for (;;) {
    const double left_ms = 1e3 * (deadline - Now());
    const bool delivered = authentic_ != authentic_before || !local_.empty();
    const int wait = !delivered && left_ms > 0.0 ? static_cast<int>(std::ceil(left_ms)) : 0;
    for (nfds_t i = 0; i < n; ++i) fds[i].revents = 0;
    if (poll(fds, n, wait) < 0 && errno != EINTR) return -1;
    bool woken = false;
    if (wake_fd >= 0 && (fds[wake_at].revents & POLLIN)) {
      uint64_t count = 0;
      if (::read(wake_fd, &count, sizeof(count)) < 0 && errno != EAGAIN) return -1;
      woken = true;
    }
    if (fds[0].revents & (POLLIN | POLLERR | POLLHUP)) {
      const int r = Drain(&lcm_);
      if (r < 0) error = true; else handled += r;
    }
    if (far_ && (fds[far_at].revents & (POLLIN | POLLERR | POLLHUP))) {
      const int r = Drain(far_.get());
      if (r < 0) error = true; else handled += r;
    }
    handled += DispatchLocal();
    if (error || woken || authentic_ != authentic_before || Now() >= deadline) break;
  }
  ServiceRetransmissions();
  return error ? -1 : handled;
}

}  // namespace fogslam_tiers
