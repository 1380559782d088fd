#include "placement.h"

#include <algorithm>

namespace fogslam_tiers {
namespace {

using Groups = std::map<int, std::vector<size_t>>;  // parent slot -> children

// Takes up to `want` children out of `groups`, whole groups first: the largest fitting
// one, or with `cost` (a group's replay work on the receiver per child) the cheapest per
// child, the larger at equal cost.
std::vector<size_t> Take(Groups* groups, int64_t want,
                         const std::function<double(int, size_t)>& cost) {
  std::vector<size_t> out;
  while (want > 0 && !groups->empty()) {
    auto best = groups->end();
    double best_cost = 0.0;
    for (auto it = groups->begin(); it != groups->end(); ++it) {
      const int64_t size = static_cast<int64_t>(it->second.size());
      if (size > want) continue;
      const double c = cost ? cost(it->first, it->second.size()) : 0.0;
      if (best == groups->end() || c < best_cost ||
          (c == best_cost && size > static_cast<int64_t>(best->second.size()))) {
        best = it;
        best_cost = c;
      }
    }
    if (best == groups->end()) {  // every group is larger: split the cheapest / smallest
      best = groups->begin();
      for (auto it = groups->begin(); it != groups->end(); ++it) {
        const double c = cost ? cost(it->first, 1) : 0.0;
        const double b = cost ? cost(best->first, 1) : 0.0;
        if (c < b || (c == b && it->second.size() < best->second.size())) best = it;
      }
      while (want > 0) {
        out.push_back(best->second.back());
        best->second.pop_back();
        --want;
      }
      break;
    }
    want -= static_cast<int64_t>(best->second.size());
    out.insert(out.end(), best->second.begin(), best->second.end());
    groups->erase(best);
  }
  return out;
}

}  // namespace

const fogslam_rbpf::TrajectoryNode* ParticleBook::Head(uint64_t id) const {
  auto it = heads.find(id);
  return it == heads.end() ? nullptr : it->second.get();
}

double ReplayUnits(const ParticleBook& book, const ReplayPricing& pricing,
                   const fogslam_rbpf::TrajectoryNode* head, const std::string& dest,
                   HeldNodes* cache) {
  if (head == nullptr) return 0.0;
  const double insert = pricing.insert_fraction;
  const double t = static_cast<double>(head->step);
  // The hub has every lineage: it inserts the scans along it, no step is recomputed.
  // With the poses sent (replay_recompute off) every receiver only inserts.
  if (dest == pricing.hub_id || !pricing.replay_recompute) return insert * (t + 1.0);
  auto it = cache->find(dest);
  if (it == cache->end()) {
    auto& set = (*cache)[dest];
    for (const auto& [id, h] : book.holder) {
      if (h != dest) continue;
      for (const fogslam_rbpf::TrajectoryNode* n = book.Head(id);
           n != nullptr && set.insert(n).second; n = n->parent.get()) {
      }
    }
    it = cache->find(dest);
  }
  // The receiver inserts its anchor's lineage (steps 0..a), then recomputes a+1..t.
  double a = -1.0;
  for (const fogslam_rbpf::TrajectoryNode* n = head; n != nullptr; n = n->parent.get())
    if (it->second.count(n)) {
      a = static_cast<double>(n->step);
      break;
    }
  return insert * (a + 1.0) + (t - a);
}

std::vector<std::string> PlaceChildren(const ParticleBook& book, const ReplayPricing& pricing,
                                       const std::vector<int>& parents,
                                       const std::map<std::string, int64_t>& split,
                                       const std::function<int(const std::string&)>& rank) {
  const size_t n = parents.size();
  std::vector<std::string> dest(n);
  std::map<std::string, int64_t> count;
  std::map<std::string, Groups> families;  // tier -> parent -> kids
  for (size_t k = 0; k < n; ++k) {
    const std::string& h = book.HolderOfSlot(parents[k]);
    auto sit = split.find(h);
    if (sit != split.end() && sit->second > 0) {
      dest[k] = h;
      ++count[h];
      families[h][parents[k]].push_back(k);
    }
  }
  Groups pool;  // children without a tier
  for (size_t k = 0; k < n; ++k)
    if (dest[k].empty()) pool[parents[k]].push_back(k);
  for (auto& [h, fams] : families) {
    const int64_t excess = count[h] - split.at(h);
    if (excess <= 0) continue;
    for (size_t k : Take(&fams, excess, nullptr)) {
      dest[k].clear();
      --count[h];
      pool[parents[k]].push_back(k);
    }
  }
  HeldNodes held;
  std::vector<std::pair<std::string, int64_t>> fill(split.begin(), split.end());
  std::stable_sort(fill.begin(), fill.end(),
                   [&](const auto& a, const auto& b) { return rank(a.first) < rank(b.first); });
  for (const auto& [w, want] : fill) {
    if (count[w] >= want) continue;
    const std::string receiver = w;
    auto cost = [&](int parent, size_t size) {
      return ReplayUnits(book, pricing, book.Head(book.slots[parent]), receiver, &held) /
             static_cast<double>(size);
    };
    for (size_t k : Take(&pool, want - count[w], cost)) {
      dest[k] = w;
      ++count[w];
    }
  }
  return dest;
}

std::map<std::string, double> PlannedReplayUnits(const ParticleBook& book,
                                                 const ReplayPricing& pricing,
                                                 const std::vector<int>& parents,
                                                 const std::vector<std::string>& dests) {
  std::map<std::string, double> units;
  HeldNodes held;
  std::map<std::string, std::unordered_set<int>> families;  // a family replays once
  for (size_t k = 0; k < parents.size(); ++k) {
    const std::string& from = book.HolderOfSlot(parents[k]);
    if (dests[k] == from || !families[dests[k]].insert(parents[k]).second) continue;
    units[dests[k]] +=
        ReplayUnits(book, pricing, book.Head(book.slots[parents[k]]), dests[k], &held);
  }
  return units;
}

}  // namespace fogslam_tiers
