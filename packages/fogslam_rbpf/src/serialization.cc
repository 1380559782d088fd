#include "fogslam_rbpf/serialization.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>

#include "fogslam_io/geometry.h"

namespace fogslam_rbpf {
namespace {

class Writer {
 public:
  template <typename T>
  void Put(const T& v) {
    out_.append(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  std::string& str() { return out_; }

 private:
  std::string out_;
};

class Reader {
 public:
  explicit Reader(const std::string& s) : s_(s) {}
  template <typename T>
  T Get(const char* what) {
    if (pos_ + sizeof(T) > s_.size()) {
      throw std::runtime_error(std::string("particle bytes: truncated at ") + what + " (offset " +
                               std::to_string(pos_) + ")");
    }
    T v;
    std::memcpy(&v, s_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  bool AtEnd() const { return pos_ == s_.size(); }
  size_t Remaining() const { return s_.size() - pos_; }

 private:
  const std::string& s_;
  size_t pos_ = 0;
};

constexpr uint32_t kMagic = 0x31505346;  // "FSP1"

struct Header {
  uint64_t id;
  Pose2D pose;
  double log_weight;
  double resolution;
  int32_t x0, y0, w, h;
  std::vector<uint64_t> hashes;
};

Header ReadHeader(Reader* r) {
  if (r->Get<uint32_t>("magic") != kMagic) throw std::runtime_error("particle bytes: bad magic");
  Header h;
  h.id = r->Get<uint64_t>("id");
  h.pose.x = r->Get<double>("pose");
  h.pose.y = r->Get<double>("pose");
  h.pose.theta = r->Get<double>("pose");
  h.log_weight = r->Get<double>("log_weight");
  h.resolution = r->Get<double>("resolution");
  h.x0 = r->Get<int32_t>("tile_x0");
  h.y0 = r->Get<int32_t>("tile_y0");
  h.w = r->Get<int32_t>("tiles_w");
  h.h = r->Get<int32_t>("tiles_h");
  // Tile coordinates within +-2^24 keep every cell index (tile * kTileSize + offset) an
  // int; the hashes that follow must be there before space is made for them.
  constexpr int64_t kMaxTile = int64_t{1} << 24;
  const auto inside = [&](int64_t t) { return t >= -kMaxTile && t <= kMaxTile; };
  if (h.w < 0 || h.h < 0 || static_cast<int64_t>(h.w) * h.h > (1LL << 26) ||
      !(h.resolution > 0.0) || !inside(h.x0) || !inside(h.y0) ||
      !inside(int64_t{h.x0} + h.w) || !inside(int64_t{h.y0} + h.h)) {
    throw std::runtime_error("particle bytes: bad map geometry");
  }
  if (static_cast<uint64_t>(h.w) * static_cast<uint64_t>(h.h) * 8 > r->Remaining()) {
    throw std::runtime_error("particle bytes: truncated at tile hash (" +
                             std::to_string(static_cast<int64_t>(h.w) * h.h) + " stated)");
  }
  h.hashes.resize(static_cast<size_t>(h.w) * h.h);
  for (auto& v : h.hashes) v = r->Get<uint64_t>("tile hash");
  return h;
}

}  // namespace

void AddTiles(const TiledGrid& map, TileStore* store) {
  for (int j = 0; j < map.tiles_h(); ++j) {
    for (int i = 0; i < map.tiles_w(); ++i) {
      const auto& t = map.tile_slot(i, j);
      if (t) store->emplace(t->Hash(), t);
    }
  }
}

std::string SerializeParticle(const Particle& p) {
  Writer w;
  w.Put(kMagic);
  w.Put(p.id);
  w.Put(p.pose.x);
  w.Put(p.pose.y);
  w.Put(p.pose.theta);
  w.Put(p.log_weight);
  w.Put(p.map.resolution());
  w.Put(static_cast<int32_t>(p.map.tile_x0()));
  w.Put(static_cast<int32_t>(p.map.tile_y0()));
  w.Put(static_cast<int32_t>(p.map.tiles_w()));
  w.Put(static_cast<int32_t>(p.map.tiles_h()));
  for (uint64_t h : p.map.TileHashes()) w.Put(h);
  const auto lineage = LineageOf(p.head.get());
  w.Put(static_cast<uint64_t>(lineage.size()));
  for (const TrajectoryNode* n : lineage) {
    w.Put(n->step);
    w.Put(n->timestamp);
    w.Put(n->pose.x);
    w.Put(n->pose.y);
    w.Put(n->pose.theta);
  }
  return std::move(w.str());
}

std::vector<uint64_t> MissingTiles(const std::string& bytes, const TileStore& store) {
  Reader r(bytes);
  const Header h = ReadHeader(&r);
  std::vector<uint64_t> missing;
  for (uint64_t v : h.hashes) {
    if (v != 0 && store.find(v) == store.end()) missing.push_back(v);
  }
  std::sort(missing.begin(), missing.end());
  missing.erase(std::unique(missing.begin(), missing.end()), missing.end());
  return missing;
}

Particle DeserializeParticle(const std::string& bytes, const TileStore& store) {
  Reader r(bytes);
  const Header h = ReadHeader(&r);
  Particle p;
  p.id = h.id;
  p.pose = h.pose;
  p.log_weight = h.log_weight;
  p.map = TiledGrid(h.resolution);
  p.map.InitGeometry(h.x0, h.y0, h.w, h.h);
  for (int j = 0; j < h.h; ++j) {
    for (int i = 0; i < h.w; ++i) {
      const uint64_t v = h.hashes[static_cast<size_t>(j) * h.w + i];
      if (v == 0) continue;
      auto it = store.find(v);
      if (it == store.end()) {
        char buf[32];
        std::snprintf(buf, sizeof(buf), "%016llx", static_cast<unsigned long long>(v));
        throw std::runtime_error(std::string("particle bytes: tile ") + buf + " missing");
      }
      p.map.SetTile(h.x0 + i, h.y0 + j, it->second);
    }
  }
  const uint64_t n = r.Get<uint64_t>("trajectory length");
  if (n > (1ULL << 28)) throw std::runtime_error("particle bytes: bad trajectory length");
  std::shared_ptr<const TrajectoryNode> head;
  for (uint64_t k = 0; k < n; ++k) {
    const uint64_t step = r.Get<uint64_t>("trajectory step");
    const double t = r.Get<double>("trajectory time");
    Pose2D q;
    q.x = r.Get<double>("trajectory pose");
    q.y = r.Get<double>("trajectory pose");
    q.theta = r.Get<double>("trajectory pose");
    head = std::make_shared<const TrajectoryNode>(std::move(head), step, t, q);
  }
  if (!r.AtEnd()) throw std::runtime_error("particle bytes: trailing data");
  p.head = std::move(head);
  return p;
}

namespace {

constexpr uint32_t kReplayMagic = 0x32525346;  // "FSR2"

uint64_t Mix(uint64_t h, uint64_t v) {
  h ^= v + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2);
  h ^= h >> 31;
  h *= 0xbf58476d1ce4e5b9ULL;
  return h ^ (h >> 29);
}

template <typename T>
uint64_t Bits(T v) {
  uint64_t b = 0;
  std::memcpy(&b, &v, sizeof(T));
  return b;
}

}  // namespace

uint64_t MapDigest(const TiledGrid& map) {
  uint64_t h = Mix(0x46535231ULL, Bits(map.resolution()));
  h = Mix(h, static_cast<uint64_t>(static_cast<uint32_t>(map.tile_x0())));
  h = Mix(h, static_cast<uint64_t>(static_cast<uint32_t>(map.tile_y0())));
  h = Mix(h, static_cast<uint64_t>(map.tiles_w()));
  h = Mix(h, static_cast<uint64_t>(map.tiles_h()));
  for (uint64_t t : map.TileHashes()) h = Mix(h, t);
  return h;
}

namespace {

Pose2D Predict(const Pose2D& prev, uint64_t step, bool with_odometry,
               const OdometryLookup& odometry, bool* ok) {
  if (!with_odometry) return prev;
  Pose2D u;
  if (!odometry || !odometry(step, &u)) {
    *ok = false;
    return prev;
  }
  return fogslam_io::Compose(prev, u);
}

}  // namespace

uint64_t TrajectoryDigest(const TrajectoryNode* head, int64_t after_step) {
  uint64_t h = 0x46535254ULL;  // "FSRT"
  for (const TrajectoryNode* n = head; n != nullptr && static_cast<int64_t>(n->step) > after_step;
       n = n->parent.get()) {
    h = Mix(h, n->step);
    h = Mix(h, Bits(n->pose.x));
    h = Mix(h, Bits(n->pose.y));
    h = Mix(h, Bits(n->pose.theta));
  }
  return h;
}

namespace {

void PutVarint(Writer* w, uint64_t v) {
  while (v >= 0x80) {
    w->Put(static_cast<uint8_t>(v | 0x80));
    v >>= 7;
  }
  w->Put(static_cast<uint8_t>(v));
}

uint64_t GetVarint(Reader* r, const char* what) {
  uint64_t v = 0;
  for (int shift = 0; shift < 64; shift += 7) {
    const uint8_t b = r->Get<uint8_t>(what);
    v |= static_cast<uint64_t>(b & 0x7f) << shift;
    if ((b & 0x80) == 0) return v;
  }
  throw std::runtime_error(std::string("replay bytes: overlong varint at ") + what);
}

}  // namespace

std::string SerializeReplay(const Particle& p, int32_t anchor_id, int64_t anchor_step,
                            const OdometryLookup& odometry, bool recompute) {
  const auto lineage = LineageOf(p.head.get());
  for (size_t k = 0; k < lineage.size(); ++k)
    if (lineage[k]->step != k)
      throw std::invalid_argument("replay: the lineage is not one node per step from 0");
  const int64_t head_step = static_cast<int64_t>(lineage.size()) - 1;
  if (anchor_step < -1 || anchor_step > head_step)
    throw std::invalid_argument("replay: anchor step " + std::to_string(anchor_step) +
                                " outside [-1, " + std::to_string(head_step) + "]");
  const size_t first = static_cast<size_t>(anchor_step + 1);
  // Step 0 is InitParticle's (no draws): any id recomputes it.
  std::vector<uint64_t> ids;
  for (size_t k = first; k < lineage.size(); ++k)
    ids.push_back(!recompute ? TrajectoryNode::kUnknownParticle
                  : k == 0   ? 0
                             : lineage[k]->particle_id);
  bool with_odometry = true;
  for (size_t k = std::max<size_t>(first, 1); k < lineage.size() && with_odometry; ++k) {
    Pose2D u;
    with_odometry = ids[k - first] != TrajectoryNode::kUnknownParticle ||
                    (odometry && odometry(lineage[k]->step, &u));
  }
  std::vector<uint64_t> words;
  for (size_t k = first; k < lineage.size(); ++k) {
    if (ids[k - first] != TrajectoryNode::kUnknownParticle) continue;
    bool ok = true;
    const Pose2D prev = k > 0 ? lineage[k - 1]->pose : Pose2D{};
    const Pose2D pred = k == 0 ? Pose2D{} : Predict(prev, k, with_odometry, odometry, &ok);
    const Pose2D& q = lineage[k]->pose;
    words.push_back(Bits(q.x) ^ Bits(pred.x));
    words.push_back(Bits(q.y) ^ Bits(pred.y));
    words.push_back(Bits(q.theta) ^ Bits(pred.theta));
  }
  Writer w;
  w.Put(kReplayMagic);
  w.Put(p.id);
  w.Put(p.pose.x);
  w.Put(p.pose.y);
  w.Put(p.pose.theta);
  w.Put(p.log_weight);
  w.Put(p.map.resolution());
  w.Put(MapDigest(p.map));
  w.Put(TrajectoryDigest(p.head.get(), anchor_step));
  w.Put(head_step);
  w.Put(anchor_id);
  w.Put(anchor_step);
  w.Put(static_cast<uint8_t>(with_odometry ? 1 : 0));
  // The ids in runs: (length, id + 1), 0 for nodes whose poses travel.
  std::vector<std::pair<uint64_t, uint64_t>> runs;
  for (uint64_t id : ids) {
    const uint64_t code = id == TrajectoryNode::kUnknownParticle ? 0 : id + 1;
    if (!runs.empty() && runs.back().second == code)
      ++runs.back().first;
    else
      runs.emplace_back(1, code);
  }
  PutVarint(&w, runs.size());
  for (const auto& [n, code] : runs) {
    PutVarint(&w, n);
    PutVarint(&w, code);
  }
  for (int b = 0; b < 8; ++b)
    for (uint64_t v : words) w.Put(static_cast<uint8_t>(v >> (8 * b)));
  return std::move(w.str());
}

bool IsReplayRecord(const std::string& bytes) {
  uint32_t magic = 0;
  if (bytes.size() < sizeof(magic)) return false;
  std::memcpy(&magic, bytes.data(), sizeof(magic));
  return magic == kReplayMagic;
}

ReplayRecord ParseReplay(const std::string& bytes) {
  Reader r(bytes);
  if (r.Get<uint32_t>("magic") != kReplayMagic) throw std::runtime_error("replay bytes: bad magic");
  ReplayRecord rec;
  rec.id = r.Get<uint64_t>("id");
  rec.pose.x = r.Get<double>("pose");
  rec.pose.y = r.Get<double>("pose");
  rec.pose.theta = r.Get<double>("pose");
  rec.log_weight = r.Get<double>("log_weight");
  rec.resolution = r.Get<double>("resolution");
  rec.map_digest = r.Get<uint64_t>("map digest");
  rec.trajectory_digest = r.Get<uint64_t>("trajectory digest");
  rec.head_step = r.Get<int64_t>("head step");
  rec.anchor_id = r.Get<int32_t>("anchor id");
  rec.anchor_step = r.Get<int64_t>("anchor step");
  rec.odometry_predicted = r.Get<uint8_t>("prediction mode") != 0;
  if (!(rec.resolution > 0.0) || rec.head_step < 0 || rec.head_step > (1LL << 28) ||
      rec.anchor_step < -1 || rec.anchor_step > rec.head_step)
    throw std::runtime_error("replay bytes: bad resolution or steps");
  const uint64_t nodes = static_cast<uint64_t>(rec.head_step - rec.anchor_step);
  const uint64_t num_runs = GetVarint(&r, "number of id runs");
  if (num_runs > nodes) throw std::runtime_error("replay bytes: more id runs than nodes");
  size_t sent = 0;
  for (uint64_t i = 0; i < num_runs; ++i) {
    const uint64_t n = GetVarint(&r, "id run length");
    const uint64_t code = GetVarint(&r, "id run id");
    if (n == 0 || n > nodes - rec.step_ids.size())
      throw std::runtime_error("replay bytes: id runs do not cover the nodes");
    rec.step_ids.insert(rec.step_ids.end(), n,
                        code == 0 ? TrajectoryNode::kUnknownParticle : code - 1);
    if (code == 0) sent += n;
  }
  if (rec.step_ids.size() != nodes)
    throw std::runtime_error("replay bytes: id runs do not cover the nodes");
  const size_t n = 3 * sent;
  if (bytes.size() < n * 8) throw std::runtime_error("replay bytes: truncated trajectory");
  rec.words.assign(n, 0);
  for (int b = 0; b < 8; ++b)
    for (auto& v : rec.words) v |= static_cast<uint64_t>(r.Get<uint8_t>("node pose")) << (8 * b);
  if (!r.AtEnd()) throw std::runtime_error("replay bytes: trailing data");
  return rec;
}

bool DecodeReplayPose(const ReplayRecord& rec, size_t sent_index, uint64_t step,
                      const Pose2D& previous, const OdometryLookup& odometry, Pose2D* q) {
  if (3 * sent_index + 2 >= rec.words.size()) return false;
  bool ok = true;
  const Pose2D pred =
      step == 0 ? Pose2D{} : Predict(previous, step, rec.odometry_predicted, odometry, &ok);
  if (!ok) return false;
  const uint64_t x = rec.words[3 * sent_index] ^ Bits(pred.x),
                 y = rec.words[3 * sent_index + 1] ^ Bits(pred.y),
                 t = rec.words[3 * sent_index + 2] ^ Bits(pred.theta);
  std::memcpy(&q->x, &x, sizeof(double));
  std::memcpy(&q->y, &y, sizeof(double));
  std::memcpy(&q->theta, &t, sizeof(double));
  return true;
}

}  // namespace fogslam_rbpf
