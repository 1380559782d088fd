#ifndef FOGSLAM_TIERS_SECURE_LCM_H_
#define FOGSLAM_TIERS_SECURE_LCM_H_

#include <array>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <deque>
#include <functional>
#include <lcm/lcm-cpp.hpp>
#include <map>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "fogslam/ack_t.hpp"

namespace fogslam_tiers {

constexpr const char* kAckChannel = "FOGSLAM_ACK";

// HMAC-SHA256 keyed by the run's shared secret, over the channel name and the encoded
// message with its hmac field zeroed. Binding the channel stops a valid message being
// replayed onto another channel.
class MessageAuthenticator {
 public:
  // Throws std::invalid_argument when the key is empty.
  explicit MessageAuthenticator(std::string key);

  std::array<uint8_t, 32> Compute(const std::string& channel, const uint8_t* bytes,
                                  size_t size) const;

  // Fills msg->hmac. T is any fogslam LCM type (they all end in `byte hmac[32]`).
  template <typename T>
  void Sign(const std::string& channel, T* msg) const {
    std::memset(msg->hmac, 0, sizeof(msg->hmac));
    const std::vector<uint8_t> bytes = EncodeMessage(*msg);
    const auto mac = Compute(channel, bytes.data(), bytes.size());
    std::memcpy(msg->hmac, mac.data(), mac.size());
  }

  // True when msg->hmac is the HMAC of msg for channel (constant-time comparison).
  template <typename T>
  bool Verify(const std::string& channel, const T& msg) const {
    T copy = msg;
    std::memset(copy.hmac, 0, sizeof(copy.hmac));
    const std::vector<uint8_t> bytes = EncodeMessage(copy);
    const auto mac = Compute(channel, bytes.data(), bytes.size());
    return ConstantTimeEqual(mac.data(), msg.hmac, mac.size());
  }

  // True when the last 32 bytes of an encoded message are the HMAC of the rest (with
  // those bytes zeroed) for channel: Verify on the wire bytes, without decoding them
  // (so forged length fields never reach a decoder).
  bool VerifyEncoded(const std::string& channel, const uint8_t* bytes, size_t size) const;

  template <typename T>
  static std::vector<uint8_t> EncodeMessage(const T& msg) {
    std::vector<uint8_t> bytes(msg.getEncodedSize());
    if (msg.encode(bytes.data(), 0, static_cast<int>(bytes.size())) < 0)
      throw std::invalid_argument("LCM encode failed: array length fields disagree with data");
    return bytes;
  }

 private:
  static bool ConstantTimeEqual(const uint8_t* a, const uint8_t* b, size_t n);
  std::string key_;
};

// The `sender` field of an encoded fogslam message, read without decoding it (LCM is
// big-endian; after the 8-byte fingerprint come utime, 8 bytes, then the string's length,
// 4 bytes with its NUL, and its characters). "" when the buffer cannot hold one.
std::string MessageSender(const lcm::ReceiveBuffer* rb);

// Why incoming messages were refused, counted, never acted upon.
struct RejectionCounters {
  int64_t undecodable = 0;     // too short, another type on a channel, or garbage
  int64_t bad_hmac = 0;        // forged, foreign key, altered or cut short in flight
  int64_t replayed = 0;        // a sequence number already seen from that sender on that channel
  int64_t injected_drops = 0;  // dropped on purpose by the loss injector (tests, testbed)
  int64_t Total() const { return undecodable + bad_hmac + replayed; }
};

// What a SecureLcm takes in. LCM's udpm provider gives every instance that receives a
// socket and a thread of its own, which take in every datagram sent to the bus (group and
// port), whatever its channel: an instance that needs less should say so.
enum class ReceiveMode {
  kSubscriptionsAndAcks,  // its subscriptions, and the acks that PublishReliable waits for
  kSubscriptionsOnly,     // its subscriptions (it never publishes reliably): forged acks
                          // are dropped by LCM's receive thread, unread
  kPublishOnly,           // nothing (a heartbeat publisher): no receive socket, no thread;
                          // Subscribe, Handle and PublishReliable throw std::logic_error
};

struct SecureLcmOptions {
  std::string url;     // LCM URL, e.g. "udpm://239.255.76.67:7667?ttl=0" or "tcpq://127.0.0.1:7700"
  std::string sender;  // this worker's id, e.g. "edge" or "cloud-1"
  std::string key;     // shared HMAC secret (from the tier config)
  ReceiveMode receive = ReceiveMode::kSubscriptionsAndAcks;
  // Reliable (acknowledged) publishing: resend after this long without an ack (doubling
  // per unanswered attempt, up to 8x), at most max_attempts times in all, then report
  // the message undeliverable.
  double retransmit_after_s = 0.2;
  int max_attempts = 25;
  // Loss injection on receive, for tests and the testbed: drop this fraction of
  // incoming messages before they are looked at (deterministic under drop_seed).
  double drop_probability = 0.0;
  uint64_t drop_seed = 1;
  // A second bus, with the senders that live on it (the edge's link to its cloud
  // workers, `far_url`, when the two links are separate buses): reliable messages to
  // those senders, and the acks of theirs, are published there directly; broadcasts
  // (Publish) stay on `url`. On each bus only the senders that live on it are heard: a
  // copy relayed from the other bus (the edge's bridge) is dropped before it is decoded.
  // A publish that fails on the far bus (its link is down) counts as lost, not as an
  // error: a reliable message is resent, an ack answered again when its message is.
  std::string far_url;
  std::vector<std::string> far_senders;
  // Prepended to every channel on the wire (and so in the HMAC): one robot's lane of a
  // run with several robots ("ROBOT2_"), whose tiers share the buses with the other
  // robots' without hearing them. The channel names of this API stay without it (the
  // byte counts too). Letters, digits and '_' only; "" for a run of one robot.
  std::string channel_prefix;

  // Returns "" when valid, else a message naming the bad field.
  std::string Validate() const;
};

// LCM with authentication, replay protection, acknowledgement and per-channel byte
// counts. Not thread-safe: one thread publishes and handles.
//
// Sequence numbers start at the wall clock in microseconds and grow by one per message,
// so a tier that restarts keeps being heard (its numbers are larger than any it used
// before). A number more than a million (1 s of the clock) above the largest a receiver
// has seen from that sender on that channel marks a new incarnation: from then on the
// receiver refuses every number more than 100000 below it, so messages of the previous
// incarnation (replayed, or late) are rejected even where it never saw them, while the
// new incarnation's own reordered and resent messages still pass.
class SecureLcm {
 public:
  // Throws std::invalid_argument on bad options, std::runtime_error when LCM cannot open.
  explicit SecureLcm(const SecureLcmOptions& options);
  SecureLcm(const SecureLcm&) = delete;
  SecureLcm& operator=(const SecureLcm&) = delete;

  // Fills utime, sender, seq and hmac, publishes, returns the encoded size in bytes.
  template <typename T>
  int64_t Publish(const std::string& channel, T* msg) {
    Stamp(Wire(channel), msg);
    const std::vector<uint8_t> bytes = MessageAuthenticator::EncodeMessage(*msg);
    PublishBytes(channel, bytes, false);
    return static_cast<int64_t>(bytes.size());
  }

  // As Publish, and keeps resending the same bytes until `receiver` acknowledges them
  // (see Subscribe's `acknowledge`). on_give_up runs once if max_attempts pass unanswered.
  //
  // When `receiver` is this instance's own sender id and this instance subscribes to
  // `channel` (the edge's coordinator and its own worker share one SecureLcm), the
  // message is handed over in-process instead: queued, and dispatched by the next
  // Handle() through the same checks as a received one (decode, HMAC, replay), but never
  // published, acknowledged, resent, loss-injected or counted in the byte counts (it
  // crosses no link; local_deliveries() counts it). It is then not seen by other
  // listeners on the bus (lcm-spy).
  template <typename T>
  int64_t PublishReliable(const std::string& channel, T* msg, const std::string& receiver,
                          std::function<void()> on_give_up = {}) {
    if (options_.receive != ReceiveMode::kSubscriptionsAndAcks)
      throw std::logic_error("SecureLcm " + options_.sender +
                             ": PublishReliable on an instance that takes no acks");
    Stamp(Wire(channel), msg);
    const std::vector<uint8_t> bytes = MessageAuthenticator::EncodeMessage(*msg);
    if (receiver == options_.sender && SubscribedHere(channel)) {
      local_.push_back({channel, bytes});
      ++local_deliveries_;
      return static_cast<int64_t>(bytes.size());
    }
    const bool far = IsFar(receiver);
    PublishBytes(channel, bytes, far);
    pending_[msg->seq] = Pending{channel, receiver, bytes, Now(), 1, std::move(on_give_up), far};
    return static_cast<int64_t>(bytes.size());
  }

  // Calls handler(msg) for every authentic, new message of type T on channel. With
  // acknowledge, every authentic copy (new or a resend) is answered with an ack_t, and
  // the handler still runs only once per message.
  template <typename T>
  void Subscribe(const std::string& channel, std::function<void(const T&)> handler,
                 bool acknowledge = false) {
    RequireReceiving("Subscribe");
    auto sub = std::make_unique<Subscription>();
    sub->owner = this;
    sub->channel = channel;
    sub->acknowledge = acknowledge;
    sub->dispatch = [this, handler = std::move(handler)](Subscription* s,
                                                         const lcm::ReceiveBuffer* rbuf,
                                                         const std::string& ch, bool local) {
      // The HMAC is checked on the wire bytes before anything is decoded: lcm-gen's
      // decoders trust the length fields (an array's count is allocated before it is
      // read; a string of length <= 0 throws), so only authentic bytes reach them, and a
      // forged message costs one HMAC.
      const auto* data = static_cast<const uint8_t*>(rbuf->data);
      const size_t size = rbuf->data_size;
      if (size < 8 + 32 || !HasFingerprint(data, static_cast<uint64_t>(T::getHash()))) {
        ++rejected_.undecodable;
        return;
      }
      if (!auth_.VerifyEncoded(ch, data, size)) {
        ++rejected_.bad_hmac;
        return;
      }
      T msg;
      int used = -1;
      try {
        used = msg.decode(data, 0, static_cast<int>(size));
      } catch (const std::exception&) {
        // Authentic but malformed (a bad length field): as undecodable.
      }
      if (used < 0 || static_cast<uint32_t>(used) != size) {
        ++rejected_.undecodable;
        return;
      }
      ++authentic_;
      const bool fresh = Admit(ch, msg.sender, msg.seq);
      if (s->acknowledge && !local)
        ack_bytes_sent_[s->channel] += Acknowledge(msg.sender, msg.seq);
      if (!fresh) return;
      if (!local) bytes_received_[s->channel] += rbuf->data_size;
      handler(msg);
    };
    lcm_.subscribeFunction(Wire(channel), &SecureLcm::OnRawNear, sub.get());
    if (far_) far_->subscribeFunction(Wire(channel), &SecureLcm::OnRawFar, sub.get());
    subscriptions_.push_back(std::move(sub));
  }

  // Waits up to timeout_ms for messages and handles them; then resends unacknowledged
  // reliable messages that are due. Returns once an authentic message (or one handed over
  // in-process) has been handled, or the time is up: rejected ones are handled (counted)
  // as they come without ending the wait. Returns the number of LCM messages handled
  // (>= 0), rejected ones included, or -1 on an LCM error.
  int Handle(int timeout_ms);
  // As Handle, and also returns early when `wake_fd` (an eventfd, or -1 for none) becomes
  // readable; its counter is then reset.
  int Handle(int timeout_ms, int wake_fd);

  // Resends due reliable messages and expires those past max_attempts.
  void ServiceRetransmissions();

  size_t pending_reliable() const { return pending_.size(); }
  const RejectionCounters& rejected() const { return rejected_; }
  int64_t retransmissions() const { return retransmissions_; }
  const std::map<std::string, int64_t>& bytes_sent() const { return bytes_sent_; }
  const std::map<std::string, int64_t>& bytes_received() const { return bytes_received_; }
  // Bytes of the acks sent (also in bytes_sent()'s ack channel), by the channel of the
  // message acknowledged.
  const std::map<std::string, int64_t>& ack_bytes_sent() const { return ack_bytes_sent_; }
  // Reliable messages to this instance itself, handed over in-process (PublishReliable).
  int64_t local_deliveries() const { return local_deliveries_; }
  // Copies heard on the bus their sender does not live on (relayed), dropped unread.
  int64_t relayed_copies_dropped() const { return relayed_copies_dropped_; }
  // Publishes on the far bus that failed (its link down), counted as lost.
  int64_t far_publish_failures() const { return far_publish_failures_; }
  bool has_far_bus() const { return far_ != nullptr; }
  const std::string& sender() const { return options_.sender; }
  const std::string& channel_prefix() const { return options_.channel_prefix; }
  // The channel as it goes on the wire (channel_prefix + channel).
  std::string Wire(const std::string& channel) const { return options_.channel_prefix + channel; }
  lcm::LCM& raw() { return lcm_; }

 private:
  struct Subscription {
    SecureLcm* owner = nullptr;
    std::string channel;  // without the prefix
    bool acknowledge = false;
    // (subscription, buffer, channel on the wire, handed over in-process)
    std::function<void(Subscription*, const lcm::ReceiveBuffer*, const std::string&, bool)>
        dispatch;
  };
  struct Pending {
    std::string channel;  // without the prefix
    std::string receiver;
    std::vector<uint8_t> bytes;
    double last_sent_s = 0.0;
    int attempts = 0;
    std::function<void()> on_give_up;
    bool far = false;  // on the far bus
  };

  // True when bytes start with LCM's 8-byte big-endian type fingerprint `hash`.
  static bool HasFingerprint(const uint8_t* bytes, uint64_t hash);
  static void OnRawNear(const lcm::ReceiveBuffer* rbuf, const std::string& channel,
                        Subscription* sub);
  static void OnRawFar(const lcm::ReceiveBuffer* rbuf, const std::string& channel,
                       Subscription* sub);
  void OnRaw(const lcm::ReceiveBuffer* rbuf, const std::string& channel, Subscription* sub,
             bool far);
  bool IsFar(const std::string& sender) const;
  // Throws std::logic_error naming `what` on a publish-only instance.
  void RequireReceiving(const char* what) const;
  // Drains what is waiting on one LCM instance (and what the handlers hand over
  // in-process); returns how many were handled, or -1 on an LCM error.
  int Drain(lcm::LCM* lcm);
  template <typename T>
  void Stamp(const std::string& channel, T* msg) {
    msg->utime = std::chrono::duration_cast<std::chrono::microseconds>(
                     std::chrono::system_clock::now().time_since_epoch())
                     .count();
    msg->sender = options_.sender;
    msg->seq = ++seq_;
    auth_.Sign(channel, msg);
  }
  // Publishes on Wire(channel); counts the bytes under `channel`.
  void PublishBytes(const std::string& channel, const std::vector<uint8_t>& bytes, bool far);
  bool SubscribedHere(const std::string& channel) const;
  // Dispatches the queued in-process messages (and those their handlers queue); returns
  // how many.
  int DispatchLocal();
  // True when (sender, seq) is new on channel; records it.
  bool Admit(const std::string& channel, const std::string& sender, int64_t seq);
  int64_t Acknowledge(const std::string& sender, int64_t seq);  // bytes sent
  void OnAck(const fogslam::ack_t& ack);
  static double Now();

  SecureLcmOptions options_;
  MessageAuthenticator auth_;
  lcm::LCM lcm_;
  std::unique_ptr<lcm::LCM> far_;  // the second bus, when far_url is set
  // LCM's TCP provider on either bus: its socket tuned (lcm_url.h, TuneTcpq).
  bool tcpq_ = false, far_tcpq_ = false;
  int tuned_fd_ = -1, far_tuned_fd_ = -1;
  int64_t seq_ = 0;
  std::vector<std::unique_ptr<Subscription>> subscriptions_;
  // Highest sequence number admitted, and the recent ones above a window floor, per
  // (channel, sender): resends within the window are recognised as duplicates.
  struct SeenWindow {
    int64_t floor = 0;               // every seq <= floor counts as seen
    int64_t max_seen = 0;            // the largest seq admitted
    std::map<int64_t, bool> recent;  // seen seqs above floor
  };
  std::map<std::pair<std::string, std::string>, SeenWindow> seen_;
  std::map<int64_t, Pending> pending_;
  // (channel without the prefix, bytes)
  std::deque<std::pair<std::string, std::vector<uint8_t>>> local_;
  int64_t local_deliveries_ = 0;
  int64_t authentic_ = 0;  // messages that passed the HMAC and decoded (Handle's wait)
  int64_t relayed_copies_dropped_ = 0;
  int64_t far_publish_failures_ = 0;
  RejectionCounters rejected_;
  int64_t retransmissions_ = 0;
  std::map<std::string, int64_t> bytes_sent_;
  std::map<std::string, int64_t> bytes_received_;
  std::map<std::string, int64_t> ack_bytes_sent_;
  std::mt19937_64 drop_rng_;
  std::uniform_real_distribution<double> drop_dist_{0.0, 1.0};
};

}  // namespace fogslam_tiers

#endif  // FOGSLAM_TIERS_SECURE_LCM_H_
