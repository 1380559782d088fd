#include "fogslam_rbpf/serialization.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>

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
      throw std::runtime_error(std::string("particle bytes: truncated at ") + what +
                               " (offset " + std::to_string(pos_) + ")");
    }
    T v;
    std::memcpy(&v, s_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  bool AtEnd() const { return pos_ == s_.size(); }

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
  if (h.w < 0 || h.h < 0 || static_cast<int64_t>(h.w) * h.h > (1LL << 26) ||
      !(h.resolution > 0.0)) {
    throw std::runtime_error("particle bytes: bad map geometry");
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

}  // namespace fogslam_rbpf
