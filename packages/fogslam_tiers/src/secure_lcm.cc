#include "fogslam_tiers/secure_lcm.h"

#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/hmac.h>
#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <stdexcept>

namespace fogslam_tiers {
namespace {

// Seen sequence numbers remembered per (channel, sender) above the floor.
constexpr size_t kSeenWindow = 4096;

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

bool MessageAuthenticator::ConstantTimeEqual(const uint8_t* a, const uint8_t* b, size_t n) {
  return CRYPTO_memcmp(a, b, n) == 0;
}

std::string SecureLcmOptions::Validate() const {
  if (url.empty()) return "url: empty LCM URL";
  if (sender.empty()) return "sender: empty worker id";
  if (key.empty()) return "key: empty HMAC key";
  if (!(retransmit_after_s > 0.0) || !std::isfinite(retransmit_after_s))
    return "retransmit_after_s: must be a positive number of seconds, got " +
           std::to_string(retransmit_after_s);
  if (max_attempts < 1) return "max_attempts: must be >= 1, got " + std::to_string(max_attempts);
  if (!(drop_probability >= 0.0 && drop_probability < 1.0))
    return "drop_probability: must be in [0, 1), got " + std::to_string(drop_probability);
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
  Subscribe<fogslam::ack_t>(kAckChannel, [this](const fogslam::ack_t& ack) { OnAck(ack); });
}

double SecureLcm::Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void SecureLcm::OnRaw(const lcm::ReceiveBuffer* rbuf, const std::string& channel,
                      Subscription* sub) {
  SecureLcm* self = sub->owner;
  if (self->options_.drop_probability > 0.0 &&
      self->drop_dist_(self->drop_rng_) < self->options_.drop_probability) {
    ++self->rejected_.injected_drops;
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
      if (sub->channel == m.first) sub->dispatch(sub, &rbuf, m.first, true);
    }
    ++handled;
  }
  return handled;
}

void SecureLcm::PublishBytes(const std::string& channel, const std::vector<uint8_t>& bytes) {
  if (lcm_.publish(channel, bytes.data(), static_cast<unsigned int>(bytes.size())) != 0)
    throw std::runtime_error("LCM publish failed on channel " + channel);
  bytes_sent_[channel] += static_cast<int64_t>(bytes.size());
}

bool SecureLcm::Admit(const std::string& channel, const std::string& sender, int64_t seq) {
  SeenWindow& w = seen_[{channel, sender}];
  if (seq <= w.floor || w.recent.count(seq) > 0) {
    ++rejected_.replayed;
    return false;
  }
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
  return Publish(kAckChannel, &ack);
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
    PublishBytes(p.channel, p.bytes);
    p.last_sent_s = now;
    ++p.attempts;
    ++retransmissions_;
    ++it;
  }
}

int SecureLcm::Handle(int timeout_ms, int wake_fd) {
  if (wake_fd < 0) return Handle(timeout_ms);
  struct pollfd fds[2] = {{lcm_.getFileno(), POLLIN, 0}, {wake_fd, POLLIN, 0}};
  if (poll(fds, 2, local_.empty() ? timeout_ms : 0) < 0 && errno != EINTR) return -1;
  if (fds[1].revents & POLLIN) {
    uint64_t count = 0;
    if (::read(wake_fd, &count, sizeof(count)) < 0 && errno != EAGAIN) return -1;
  }
  return Handle(0);  // drains what came in on the LCM socket
}

int SecureLcm::Handle(int timeout_ms) {
  // handleTimeout dispatches one message per call: drain what is queued, so a burst
  // does not overflow LCM's receive buffer while we wait.
  // In-process messages first: they are already here, so LCM is not waited on.
  int handled = DispatchLocal();
  int r = lcm_.handleTimeout(handled > 0 || !local_.empty() ? 0 : timeout_ms);
  while (r > 0) {
    ++handled;
    r = lcm_.handleTimeout(0);
    handled += DispatchLocal();  // what the handlers just sent to themselves
  }
  handled += DispatchLocal();
  ServiceRetransmissions();
  return r < 0 ? -1 : handled;
}

}  // namespace fogslam_tiers
