// The joint decision's exact solver (docs/offload.md "Several robots").
//
// Why it is exact, in short (the doc has the proof):
// * For per-robot limits e_r on the makespan, the least cost G(e) is a transportation
//   problem once each shared tier's binding robot is fixed: a shared tier holding robot
//   r's particles must finish within e_r, so its load is capped by the tightest e_r among
//   the robots it serves. Enumerating that tightest limit per shared tier ("levels") makes
//   each case a plain transportation problem (robots supply their counts, tiers take up to
//   their capacities), solved exactly in integers by successive shortest paths (the
//   constraint matrix is a network matrix). The least over the cases is G(e), and G can
//   only fall as the limits grow.
// * Every split's robot makespans lie on the lattice of tier finish times F_k + n*T_k.
//   A node is a box [a, b] of limits on that lattice; every split with makespans in the
//   box costs >= G(b) and has a time term >= the time term of a, so G(b) + rho*time(a) is
//   a valid bound. The split attaining G(b) is feasible (an incumbent), and when its own
//   makespans are <= a it attains the bound and closes the box. Otherwise the box is
//   halved on the lattice along a dimension it violates.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "fogslam_offload/joint_model.h"

namespace fogslam_offload {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Min-cost flow on source -> robots -> (own tier | shared tiers) -> sink, by successive
// shortest paths. A residual path runs source -> robot (-> shared tier -> robot, back along
// a flow)* -> own tier or shared tier -> sink, so the shortest path is a Bellman-Ford over
// the robot-tier pairs only (R + J labels). Supplies have lower bounds: phase 1 routes every
// robot's minimum (supply_ = the minimums), phase 2 the rest (supply_ = maximum - minimum;
// nothing flows back to the source, so the phase 1 flow stays).
class Transport {
 public:
  void Reset(int robots, int shared) {
    R_ = robots;
    J_ = shared;
    const size_t r = static_cast<size_t>(robots), rj = static_cast<size_t>(robots * shared);
    supply_.assign(r, 0);
    own_cap_.assign(r, 0);
    own_flow_.assign(r, 0);
    own_cost_.assign(r, 0.0);
    cap_.assign(static_cast<size_t>(shared), 0);
    load_.assign(static_cast<size_t>(shared), 0);
    allowed_.assign(rj, 0);
    cost_rj_.assign(rj, 0.0);
    flow_.assign(rj, 0);
    dr_.resize(r);
    dj_.resize(static_cast<size_t>(shared));
    pr_.resize(r);
    pj_.resize(static_cast<size_t>(shared));
    cost_ = 0.0;
  }
  void SetRobot(int r, int64_t supply, int64_t own_cap, double own_cost) {
    supply_[static_cast<size_t>(r)] = supply;
    own_cap_[static_cast<size_t>(r)] = own_cap;
    own_cost_[static_cast<size_t>(r)] = own_cost;
  }
  void SetSupply(int r, int64_t supply) { supply_[static_cast<size_t>(r)] = supply; }
  void Allow(int r, int j, double cost) {
    allowed_[static_cast<size_t>(r * J_ + j)] = 1;
    cost_rj_[static_cast<size_t>(r * J_ + j)] = cost;
  }
  void SetCap(int j, int64_t cap) { cap_[static_cast<size_t>(j)] = cap; }
  int64_t OwnFlow(int r) const { return own_flow_[static_cast<size_t>(r)]; }
  int64_t Flow(int r, int j) const { return flow_[static_cast<size_t>(r * J_ + j)]; }

  // Pushes up to `amount` more units along cheapest paths; returns the units pushed. Stops
  // early once the flow cannot cost less than `cutoff`: the costs are >= 0, so the
  // shortest path's cost only grows while a phase pushes, and a later phase adds >= 0.
  int64_t Push(int64_t amount, double cutoff = kInf) {
    int64_t pushed = 0;
    while (pushed < amount) {
      for (int r = 0; r < R_; ++r) {
        dr_[static_cast<size_t>(r)] = supply_[static_cast<size_t>(r)] > 0 ? 0.0 : kInf;
        pr_[static_cast<size_t>(r)] = -1;
      }
      std::fill(dj_.begin(), dj_.end(), kInf);
      for (int round = 0; round <= R_ + J_; ++round) {
        bool changed = false;
        for (int r = 0; r < R_; ++r) {
          const double d = dr_[static_cast<size_t>(r)];
          if (d == kInf) continue;
          for (int j = 0; j < J_; ++j) {
            const size_t i = static_cast<size_t>(r * J_ + j);
            if (!allowed_[i]) continue;
            if (Better(d + cost_rj_[i], dj_[static_cast<size_t>(j)])) {
              dj_[static_cast<size_t>(j)] = d + cost_rj_[i];
              pj_[static_cast<size_t>(j)] = r;
              changed = true;
            }
          }
        }
        for (int j = 0; j < J_; ++j) {
          const double d = dj_[static_cast<size_t>(j)];
          if (d == kInf) continue;
          for (int r = 0; r < R_; ++r) {
            const size_t i = static_cast<size_t>(r * J_ + j);
            if (flow_[i] <= 0) continue;
            if (Better(d - cost_rj_[i], dr_[static_cast<size_t>(r)])) {
              dr_[static_cast<size_t>(r)] = d - cost_rj_[i];
              pr_[static_cast<size_t>(r)] = j;
              changed = true;
            }
          }
        }
        if (!changed) break;
      }
      // The path's last arc: a robot's own tier (end >= 0) or a shared tier (-1 - j).
      double path = kInf;
      int end = 0;
      bool found = false;
      for (int r = 0; r < R_; ++r) {
        if (own_flow_[static_cast<size_t>(r)] >= own_cap_[static_cast<size_t>(r)]) continue;
        const double d = dr_[static_cast<size_t>(r)] + own_cost_[static_cast<size_t>(r)];
        if (Better(d, path)) {
          path = d;
          end = r;
          found = true;
        }
      }
      for (int j = 0; j < J_; ++j) {
        if (load_[static_cast<size_t>(j)] >= cap_[static_cast<size_t>(j)]) continue;
        if (Better(dj_[static_cast<size_t>(j)], path)) {
          path = dj_[static_cast<size_t>(j)];
          end = -1 - j;
          found = true;
        }
      }
      if (!found) break;
      if (cost_ + static_cast<double>(amount - pushed) * std::max(path, 0.0) >= cutoff) {
        return pushed;
      }
      // Bottleneck, walking back to the source.
      int64_t bottleneck = amount - pushed;
      int r = end;
      if (end >= 0) {
        bottleneck = std::min(bottleneck, own_cap_[static_cast<size_t>(r)] - own_flow_[static_cast<size_t>(r)]);
      } else {
        const int j = -1 - end;
        bottleneck = std::min(bottleneck, cap_[static_cast<size_t>(j)] - load_[static_cast<size_t>(j)]);
        r = pj_[static_cast<size_t>(j)];
      }
      int steps = 0;
      while (pr_[static_cast<size_t>(r)] >= 0) {
        const int j = pr_[static_cast<size_t>(r)];
        bottleneck = std::min(bottleneck, flow_[static_cast<size_t>(r * J_ + j)]);
        r = pj_[static_cast<size_t>(j)];
        if (++steps > R_ + J_) return pushed;  // a rounding cycle: stop, the caller checks
      }
      bottleneck = std::min(bottleneck, supply_[static_cast<size_t>(r)]);
      // Augment.
      r = end;
      if (end >= 0) {
        own_flow_[static_cast<size_t>(r)] += bottleneck;
      } else {
        const int j = -1 - end;
        load_[static_cast<size_t>(j)] += bottleneck;
        r = pj_[static_cast<size_t>(j)];
        flow_[static_cast<size_t>(r * J_ + j)] += bottleneck;
      }
      while (pr_[static_cast<size_t>(r)] >= 0) {
        const int j = pr_[static_cast<size_t>(r)];
        flow_[static_cast<size_t>(r * J_ + j)] -= bottleneck;  // r leaves j ...
        r = pj_[static_cast<size_t>(j)];
        flow_[static_cast<size_t>(r * J_ + j)] += bottleneck;  // ... for the robot before it
      }
      supply_[static_cast<size_t>(r)] -= bottleneck;
      pushed += bottleneck;
      cost_ += static_cast<double>(bottleneck) * path;
    }
    return pushed;
  }

 private:
  // Strictly shorter by more than rounding: residual cycles of cost 0 (up to rounding)
  // must not relax forever.
  static bool Better(double d, double than) {
    return d < than && (than == kInf || than - d > 1e-12 * (1.0 + std::fabs(than)));
  }

  int R_ = 0, J_ = 0;
  std::vector<int64_t> supply_, own_cap_, own_flow_, cap_, load_, flow_;
  std::vector<double> own_cost_, cost_rj_, dr_, dj_;
  std::vector<char> allowed_;
  std::vector<int> pr_, pj_;
  double cost_ = 0.0;  // of the flow pushed so far, from the paths' lengths
};

class JointSearch {
 public:
  JointSearch(const JointModel& model, const SolveOptions& options)
      : m_(model), opt_(options), R_(static_cast<int>(model.robots.size())),
        J_(static_cast<int>(model.shared.size())), W_(1 + J_) {
    lo_.resize(static_cast<size_t>(R_));
    hi_.resize(static_cast<size_t>(R_));
    own_cap_.resize(static_cast<size_t>(R_));
    need_ = 0;
    for (int r = 0; r < R_; ++r) {
      const JointRobot& rb = Robot(r);
      hi_[static_cast<size_t>(r)] = rb.particles;
      lo_[static_cast<size_t>(r)] = rb.min_particles ? *rb.min_particles : rb.particles;
      need_ += lo_[static_cast<size_t>(r)];
      int64_t cap = rb.own.available ? rb.particles : 0;
      for (const Budget& b : rb.own.budgets) cap = LargestCount(b.per_particle, b.budget, cap);
      own_cap_[static_cast<size_t>(r)] = cap;
    }
    weighted_ = m_.objective == JointObjective::kWeightedSum;
    dims_ = weighted_ ? R_ : 1;
    levels_.resize(static_cast<size_t>(J_));
    load_.resize(static_cast<size_t>(J_));
    finish_.resize(static_cast<size_t>(J_));
    mk_.resize(static_cast<size_t>(R_));
    dim_mk_.resize(static_cast<size_t>(dims_));
    e_.resize(static_cast<size_t>(R_));
    caps_.resize(static_cast<size_t>(J_));
    users_from_.resize(static_cast<size_t>(J_));
    scratch_.resize(static_cast<size_t>(R_ * W_));
    // Each robot's tiers cheapest first, the lower index first at equal cost.
    order_.resize(static_cast<size_t>(R_));
    for (int r = 0; r < R_; ++r) {
      auto& o = order_[static_cast<size_t>(r)];
      for (int k = 0; k < W_; ++k) o.push_back(k);
      const JointRobot& rb = Robot(r);
      auto unit = [&rb](int k) { return k == 0 ? rb.own.cost : rb.shared_cost[static_cast<size_t>(k - 1)]; };
      std::stable_sort(o.begin(), o.end(), [&](int p, int q) { return unit(p) < unit(q); });
    }
  }

  JointSolveResult Run() {
    JointSolveResult res;
    if (R_ == 0) {
      res.status = SolveStatus::kOptimal;
      return res;
    }
    // The largest feasible total at the loosest limits (the deadlines): the count rule.
    for (int r = 0; r < R_; ++r) e_[static_cast<size_t>(r)] = Robot(r).deadline_s;
    int64_t full = 0;
    for (int r = 0; r < R_; ++r) full += hi_[static_cast<size_t>(r)];
    total_ = full;
    const int64_t most = LargestTotal();
    if (most < 0) return res;  // not even the minimum counts fit
    total_ = most;
    fixed_counts_ = most == full;  // every robot places all its particles

    std::vector<int64_t> x_sat;
    double cost_sat = 0;
    if (!LeastCost(&x_sat, &cost_sat)) return res;  // cannot happen: `most` fits
    Incumbent(x_sat);
    if (m_.rho > 0) Search(x_sat);

    res.status = nodes_ >= opt_.node_limit ? SolveStatus::kLimit : SolveStatus::kOptimal;
    res.x.assign(static_cast<size_t>(R_), std::vector<int64_t>(static_cast<size_t>(W_), 0));
    res.particles.resize(static_cast<size_t>(R_));
    for (int r = 0; r < R_; ++r) {
      int64_t n = 0;
      for (int k = 0; k < W_; ++k) {
        const int64_t v = best_x_[static_cast<size_t>(r * W_ + k)];
        res.x[static_cast<size_t>(r)][static_cast<size_t>(k)] = v;
        n += v;
      }
      res.particles[static_cast<size_t>(r)] = n;
      res.degraded = res.degraded || n < hi_[static_cast<size_t>(r)];
    }
    res.cost = JointSplitCost(m_, res.x);
    res.makespans_s = JointMakespans(m_, res.x);
    res.worst_makespan_s = 0;
    for (double v : res.makespans_s) res.worst_makespan_s = std::max(res.worst_makespan_s, v);
    res.objective = res.cost + m_.rho * JointTimeTerm(m_, res.makespans_s);
    res.nodes = nodes_;
    res.flows = flows_;
    return res;
  }

 private:
  const JointRobot& Robot(int r) const { return m_.robots[static_cast<size_t>(r)]; }
  const Tier& Shared(int j) const { return m_.shared[static_cast<size_t>(j)]; }

  // Largest lattice value of dimension d that is <= v; 0 when none.
  double Floor(int d, double v) const {
    double best = 0.0;
    ForDimTiers(d, [&](const Tier& t, int64_t cap) {
      if (!t.available || cap <= 0) return;
      const int64_t n = LargestAffineCount(t.fixed_s, t.time_s, v, cap);
      if (n >= 1) best = std::max(best, t.fixed_s + static_cast<double>(n) * t.time_s);
    });
    return best;
  }
  // Smallest lattice value of dimension d that is > v; +inf when none.
  double Ceil(int d, double v) const {
    double best = kInf;
    ForDimTiers(d, [&](const Tier& t, int64_t cap) {
      if (!t.available || cap <= 0) return;
      const int64_t n = LargestAffineCount(t.fixed_s, t.time_s, v, cap);
      if (n >= cap) return;
      const double value = t.fixed_s + static_cast<double>(n + 1) * t.time_s;
      if (value > v) best = std::min(best, value);
    });
    return best;
  }
  // The tiers whose finish times make up dimension d's lattice: with the worst-robot
  // objective every tier, with the weighted sum robot d's own tier and the shared tiers.
  template <typename F>
  void ForDimTiers(int d, F&& f) const {
    for (int r = 0; r < R_; ++r) {
      if (weighted_ && r != d) continue;
      f(Robot(r).own, own_cap_[static_cast<size_t>(r)]);
    }
    for (const Tier& t : m_.shared) f(t, total_);
  }

  double TimeTerm(const double* per_dim) const {
    if (!weighted_) return per_dim[0];
    double t = 0;
    for (int r = 0; r < R_; ++r) t += Robot(r).weight * per_dim[r];
    return t;
  }

  // Robot makespans of a flat split into mk_, and per dimension into dim_mk_.
  void Makespans(const std::vector<int64_t>& x) {
    for (int j = 0; j < J_; ++j) {
      int64_t load = 0;
      for (int r = 0; r < R_; ++r) load += x[static_cast<size_t>(r * W_ + 1 + j)];
      const Tier& t = Shared(j);
      finish_[static_cast<size_t>(j)] = load > 0 ? t.fixed_s + static_cast<double>(load) * t.time_s : 0.0;
    }
    double worst = 0;
    for (int r = 0; r < R_; ++r) {
      const Tier& own = Robot(r).own;
      const int64_t n = x[static_cast<size_t>(r * W_)];
      double m = n > 0 ? own.fixed_s + static_cast<double>(n) * own.time_s : 0.0;
      for (int j = 0; j < J_; ++j) {
        if (x[static_cast<size_t>(r * W_ + 1 + j)] > 0) m = std::max(m, finish_[static_cast<size_t>(j)]);
      }
      mk_[static_cast<size_t>(r)] = m;
      worst = std::max(worst, m);
    }
    if (weighted_) {
      for (int r = 0; r < R_; ++r) dim_mk_[static_cast<size_t>(r)] = mk_[static_cast<size_t>(r)];
    } else {
      dim_mk_[0] = worst;
    }
  }

  double Cost(const std::vector<int64_t>& x) const {
    double c = 0.0;
    for (int r = 0; r < R_; ++r) {
      const JointRobot& rb = Robot(r);
      c += rb.own.cost * static_cast<double>(x[static_cast<size_t>(r * W_)]);
      for (int j = 0; j < J_; ++j)
        c += rb.shared_cost[static_cast<size_t>(j)] * static_cast<double>(x[static_cast<size_t>(r * W_ + 1 + j)]);
    }
    return c;
  }

  // For limits e_: per shared tier the distinct loads it may take, as levels ascending in
  // the limit v: (v, the most particles it may hold finishing by v). A tier holding robot
  // r's particles must finish by e_r, so its level is the least e_r among the robots it
  // serves. Of limits with the same capacity only the lowest is kept (it admits the most
  // robots); levels of capacity 0 are dropped (any level allows an empty tier).
  void Levels() {
    sorted_.assign(e_.begin(), e_.end());
    std::sort(sorted_.begin(), sorted_.end());
    sorted_.erase(std::unique(sorted_.begin(), sorted_.end()), sorted_.end());
    for (int j = 0; j < J_; ++j) {
      auto& lv = levels_[static_cast<size_t>(j)];
      lv.clear();
      const Tier& t = Shared(j);
      if (!t.available) continue;
      for (double v : sorted_) {
        const int64_t cap = LargestAffineCount(t.fixed_s, t.time_s, v, total_);
        if (cap == 0) continue;
        if (lv.empty() || lv.back().second != cap) lv.push_back({v, cap});
      }
    }
  }

  void Build() {
    ++flows_;
    tr_.Reset(R_, J_);
    for (int r = 0; r < R_; ++r) {
      const JointRobot& rb = Robot(r);
      tr_.SetRobot(r, lo_[static_cast<size_t>(r)], OwnCap(r), rb.own.cost);
      for (int j = 0; j < J_; ++j) {
        if (caps_[static_cast<size_t>(j)] <= 0 || e_[static_cast<size_t>(r)] < users_from_[static_cast<size_t>(j)]) continue;
        tr_.Allow(r, j, rb.shared_cost[static_cast<size_t>(j)]);
      }
    }
    for (int j = 0; j < J_; ++j) tr_.SetCap(j, caps_[static_cast<size_t>(j)]);
  }

  int64_t OwnCap(int r) const {
    const Tier& own = Robot(r).own;
    return LargestAffineCount(own.fixed_s, own.time_s, e_[static_cast<size_t>(r)], own_cap_[static_cast<size_t>(r)]);
  }

  // Routes every robot's minimum, then up to total_ in all; returns the total routed, or -1
  // when the minimums do not fit.
  int64_t Route(double cutoff = kInf) {
    if (tr_.Push(need_, cutoff) < need_) return -1;
    for (int r = 0; r < R_; ++r) tr_.SetSupply(r, hi_[static_cast<size_t>(r)] - lo_[static_cast<size_t>(r)]);
    return need_ + (total_ > need_ ? tr_.Push(total_ - need_, cutoff) : 0);
  }

  void ReadSplit(std::vector<int64_t>* x) const {
    x->assign(static_cast<size_t>(R_ * W_), 0);
    for (int r = 0; r < R_; ++r) {
      (*x)[static_cast<size_t>(r * W_)] = tr_.OwnFlow(r);
      for (int j = 0; j < J_; ++j) (*x)[static_cast<size_t>(r * W_ + 1 + j)] = tr_.Flow(r, j);
    }
  }

  // The first shared tier whose load exceeds what it may hold by the least limit among
  // the robots it serves (-1 when none), and that robot's limit.
  int Violated(const std::vector<int64_t>& x, double* binding) const {
    for (int j = 0; j < J_; ++j) {
      int64_t load = 0;
      double least = kInf;
      for (int r = 0; r < R_; ++r) {
        const int64_t v = x[static_cast<size_t>(r * W_ + 1 + j)];
        load += v;
        if (v > 0) least = std::min(least, e_[static_cast<size_t>(r)]);
      }
      if (load == 0) continue;
      const Tier& t = Shared(j);
      if (load > LargestAffineCount(t.fixed_s, t.time_s, least, total_)) {
        *binding = least;
        return j;
      }
    }
    return -1;
  }

  // The largest total that fits within the deadlines (-1 when the minimums do not): the
  // search below over level ranges, maximising the flow instead of minimising cost.
  int64_t LargestTotal() {
    int64_t best = -1;
    ForLevelRanges(need_, [&] {
      Build();
      const int64_t f = Route();
      if (f < 0) return false;
      ReadSplit(&scratch_);
      double binding = 0;
      const int j = Violated(scratch_, &binding);
      if (j < 0) best = std::max(best, f);
      return j >= 0 && f > best;  // branch only where a larger total may still be found
    });
    return best;
  }

  static constexpr int kAloneInfeasible = -1, kAloneOverlaps = 0, kAloneFits = 1;

  // Fills each robot's cheapest admitted tiers first up to the case's capacities (caps_,
  // users_from_), as if it were the only robot; writes the split to scratch_ and its cost.
  // kAloneInfeasible: some robot cannot place its particles (neither can any split of the
  // case); kAloneFits: the robots' loads fit every shared tier together, so the split is
  // the case's least cost; kAloneOverlaps otherwise (the cost is then a lower bound).
  int EachAlone(double* cost) {
    double c = 0;
    std::fill(scratch_.begin(), scratch_.end(), 0);
    std::fill(load_.begin(), load_.end(), 0);
    for (int r = 0; r < R_; ++r) {
      const JointRobot& rb = Robot(r);
      int64_t left = hi_[static_cast<size_t>(r)];
      for (int k : order_[static_cast<size_t>(r)]) {
        if (left == 0) break;
        int64_t room;
        double unit;
        if (k == 0) {
          room = OwnCap(r);
          unit = rb.own.cost;
        } else {
          const int j = k - 1;
          if (e_[static_cast<size_t>(r)] < users_from_[static_cast<size_t>(j)]) continue;
          room = caps_[static_cast<size_t>(j)];
          unit = rb.shared_cost[static_cast<size_t>(j)];
        }
        const int64_t take = std::min(left, room);
        if (take <= 0) continue;
        scratch_[static_cast<size_t>(r * W_ + k)] = take;
        if (k > 0) load_[static_cast<size_t>(k - 1)] += take;
        c += unit * static_cast<double>(take);
        left -= take;
      }
      if (left > 0) return kAloneInfeasible;
    }
    *cost = c;
    for (int j = 0; j < J_; ++j)
      if (load_[static_cast<size_t>(j)] > caps_[static_cast<size_t>(j)]) return kAloneOverlaps;
    // The cost is recomputed from the split, as for a flow's.
    *cost = Cost(scratch_);
    return kAloneFits;
  }

  // The least-cost split placing total_ particles within limits e_; false when none.
  // Cases that cannot cost less than `cutoff` are skipped: false also when no split costs
  // less than it.
  bool LeastCost(std::vector<int64_t>* x, double* cost, double cutoff = kInf) {
    bool found = false;
    double best = kInf;
    ForLevelRanges(total_, [&] {
      double c = 0;
      // Each robot alone on the case's capacities: a relaxation (the shared capacities
      // are not divided among the robots). When its loads fit, it is the case's optimum.
      const int fit = fixed_counts_ ? EachAlone(&c) : 0;
      if (fit == kAloneInfeasible) return false;
      const double limit =
          found ? std::min(cutoff, best - opt_.relative_tolerance * std::fabs(best)) : cutoff;
      if (c >= limit) return false;
      if (fit != kAloneFits) {
        Build();
        if (Route(limit) != total_) return false;
        ReadSplit(&scratch_);
        c = Cost(scratch_);
      }
      if (c >= limit) return false;
      double binding = 0;
      if (Violated(scratch_, &binding) >= 0) return true;  // a lower bound only: branch
      found = true;
      best = c;
      *x = scratch_;
      return false;
    });
    if (found) *cost = best;
    return found;
  }

  // Branch-and-bound over the cases of each shared tier's level (see Levels): a node is a
  // range [lo_j, hi_j] of levels per tier; its relaxation lets tier j serve every robot
  // admitted at level lo_j and hold the capacity of level hi_j, which relaxes every case in
  // the range. Ranges whose capacities cannot hold `least_room` particles are dropped.
  // visit() solves the relaxation (caps_ and users_from_ are set here) into scratch_ and
  // returns true to branch; a tier the split overloads for its least served limit u is split into the levels <= u
  // (capacity at most that of u: the flow's load is cut off) and those > u (the robot of
  // limit u is no longer served). Both are smaller, and together they hold every case.
  template <typename F>
  void ForLevelRanges(int64_t least_room, F&& visit) {
    Levels();
    range_stack_.clear();
    for (int j = 0; j < J_; ++j) {
      range_stack_.push_back(0);
      range_stack_.push_back(static_cast<int>(levels_[static_cast<size_t>(j)].size()) - 1);
    }
    const size_t width = static_cast<size_t>(2 * J_);
    std::vector<int>& range = range_;
    while (range_stack_.size() >= width && (J_ > 0 || !range_done_)) {
      range.assign(range_stack_.end() - static_cast<long>(width), range_stack_.end());
      range_stack_.resize(range_stack_.size() - width);
      int64_t room = 0;
      for (int r = 0; r < R_; ++r) room += OwnCap(r);
      for (int j = 0; j < J_; ++j) {
        const auto& lv = levels_[static_cast<size_t>(j)];
        const int lo = range[static_cast<size_t>(2 * j)], hi = range[static_cast<size_t>(2 * j + 1)];
        if (hi < lo) {  // the tier takes nothing
          caps_[static_cast<size_t>(j)] = 0;
          users_from_[static_cast<size_t>(j)] = kInf;
        } else {
          caps_[static_cast<size_t>(j)] = lv[static_cast<size_t>(hi)].second;
          users_from_[static_cast<size_t>(j)] = lv[static_cast<size_t>(lo)].first;
        }
        room += caps_[static_cast<size_t>(j)];
      }
      if (J_ == 0) range_done_ = true;
      if (room < least_room) continue;  // the tiers cannot hold the particles
      if (!visit()) {
        if (J_ == 0) break;
        continue;
      }
      double binding = 0;
      const int j = Violated(scratch_, &binding);
      if (j < 0) continue;
      const auto& lv = levels_[static_cast<size_t>(j)];
      const int lo = range[static_cast<size_t>(2 * j)], hi = range[static_cast<size_t>(2 * j + 1)];
      int u = lo;  // the last level whose limit is <= binding
      while (u + 1 <= hi && lv[static_cast<size_t>(u + 1)].first <= binding) ++u;
      // Upper part first on the stack, so the lower (smaller capacity) part is solved after.
      std::vector<int> upper = range, lower = range;
      upper[static_cast<size_t>(2 * j)] = u + 1;
      lower[static_cast<size_t>(2 * j + 1)] = u;
      if (u + 1 <= hi) range_stack_.insert(range_stack_.end(), upper.begin(), upper.end());
      range_stack_.insert(range_stack_.end(), lower.begin(), lower.end());
    }
    range_done_ = false;
  }

  void Incumbent(const std::vector<int64_t>& x) {
    Makespans(x);
    const double obj = Cost(x) + m_.rho * TimeTerm(dim_mk_.data());
    if (best_x_.empty() || obj < best_obj_) {
      best_obj_ = obj;
      best_x_ = x;
    }
  }

  void SetLimits(const std::vector<double>& b) {
    for (int r = 0; r < R_; ++r) {
      e_[static_cast<size_t>(r)] = std::min(b[static_cast<size_t>(weighted_ ? r : 0)], Robot(r).deadline_s);
    }
  }

  struct Node {
    std::vector<double> a, b;
    bool known = false;  // x/cost at b already computed (the parent's top corner)
    std::vector<int64_t> x;
    double cost = 0;
  };

  Node& Push() {
    if (top_ == stack_.size()) stack_.emplace_back();
    return stack_[top_++];
  }

  void Search(const std::vector<int64_t>& x_sat) {
    Makespans(x_sat);
    Node& root = Push();
    root.known = false;
    root.b.resize(static_cast<size_t>(dims_));
    if (!weighted_) {
      // A split slower than x_sat costs at least as much: it cannot be better.
      root.b[0] = dim_mk_[0];
    } else {
      // rho * w_r * m_r <= rho * time(x) <= objective(x_sat) - cost(x) <= rho * time(x_sat)
      // for any split no worse than x_sat (whose cost is the least of all).
      const double time_sat = TimeTerm(dim_mk_.data());
      for (int r = 0; r < R_; ++r) {
        const double cap = time_sat / Robot(r).weight * (1.0 + 1e-9);
        root.b[static_cast<size_t>(r)] = Floor(r, std::min(cap, Robot(r).deadline_s));
      }
    }
    root.a.resize(static_cast<size_t>(dims_));
    for (int d = 0; d < dims_; ++d) stack_[0].a[static_cast<size_t>(d)] = LeastMakespan(d);
    Node n;
    while (top_ > 0) {
      if (nodes_ >= opt_.node_limit) return;
      n = stack_[--top_];
      ++nodes_;
      const double time_a = TimeTerm(n.a.data());
      if (n.known && Pruned(n.cost + m_.rho * time_a)) continue;
      if (!n.known) {
        SetLimits(n.b);
        // Only a split cheaper than the incumbent less the box's least time term can help.
        const double cutoff =
            best_obj_ - opt_.relative_tolerance * std::fabs(best_obj_) - m_.rho * time_a;
        if (!LeastCost(&n.x, &n.cost, cutoff)) continue;
        Incumbent(n.x);
        if (Pruned(n.cost + m_.rho * time_a)) continue;
      }
      Makespans(n.x);
      // The dimension the split exceeds most (weighted), if any.
      int d = -1;
      double worst = 0;
      for (int k = 0; k < dims_; ++k) {
        const double over = (dim_mk_[static_cast<size_t>(k)] - n.a[static_cast<size_t>(k)]) *
                            (weighted_ ? Robot(k).weight : 1.0);
        if (over > worst) {
          worst = over;
          d = k;
        }
      }
      if (d < 0) continue;  // the split attains the bound: the box is closed
      // Worst-robot objective: a split of the box slower than this one costs at least as
      // much (G(b) is the least cost of the box), so only [a, its makespan] is left.
      if (!weighted_) n.b[0] = dim_mk_[0];
      const double ad = n.a[static_cast<size_t>(d)], bd = n.b[static_cast<size_t>(d)];
      const double mid = ad + 0.5 * (bd - ad);
      const double up = Ceil(d, mid), down = Floor(d, mid);
      // Depth first, the lower half first (pushed last). The upper half keeps the top
      // corner, so its split and cost are known.
      if (up <= bd) {
        n.a[static_cast<size_t>(d)] = up;
        if (!Pruned(n.cost + m_.rho * TimeTerm(n.a.data()))) {
          Node& upper = Push();
          upper = n;
          upper.known = true;
        }
        n.a[static_cast<size_t>(d)] = ad;
      }
      if (down >= ad) {
        Node& lower = Push();
        lower.a = n.a;
        lower.b = n.b;
        lower.b[static_cast<size_t>(d)] = down;
        lower.known = false;
      }
    }
  }

  // A lower bound on dimension d's makespan in every split placing the particles: the
  // least lattice value t at which the tiers' capacities alone (every tier may serve every
  // robot) can hold them (with the weighted sum: robot d's minimum). Found by bisection
  // on the lattice; each probe is closed-form.
  double LeastMakespan(int d) {
    auto room = [&](double t) {
      int64_t own = 0, shared = 0;
      for (int r = 0; r < R_; ++r) {
        if (weighted_ && r != d) continue;
        const Tier& o = Robot(r).own;
        own += LargestAffineCount(o.fixed_s, o.time_s, std::min(t, Robot(r).deadline_s),
                                  own_cap_[static_cast<size_t>(r)]);
      }
      for (const Tier& s : m_.shared) {
        if (s.available) shared += LargestAffineCount(s.fixed_s, s.time_s, t, total_);
      }
      return own + shared;
    };
    const int64_t need = weighted_ ? lo_[static_cast<size_t>(d)] : total_;
    if (need == 0) return 0.0;
    double lo = 0.0, hi = stack_[0].b[static_cast<size_t>(d)];
    if (room(lo) >= need) return 0.0;
    // room(hi) >= need: the root's top corner holds a split. Invariant: room(lo) < need.
    for (int i = 0; i < 200 && lo < hi; ++i) {
      const double mid = Floor(d, lo + 0.5 * (hi - lo));
      if (mid <= lo) {
        hi = Ceil(d, lo);
        break;
      }
      if (room(mid) >= need) hi = mid;
      else lo = mid;
    }
    return std::min(hi, stack_[0].b[static_cast<size_t>(d)]);
  }

  bool Pruned(double bound) const {
    return bound >= best_obj_ - opt_.relative_tolerance * std::fabs(best_obj_);
  }

  const JointModel& m_;
  const SolveOptions& opt_;
  const int R_, J_, W_;
  bool weighted_ = false;
  int dims_ = 1;
  std::vector<int64_t> lo_, hi_, own_cap_;
  int64_t need_ = 0;
  int64_t total_ = 0;
  std::vector<double> e_, sorted_, finish_, mk_, dim_mk_, users_from_;
  std::vector<int64_t> load_, caps_;
  std::vector<std::vector<std::pair<double, int64_t>>> levels_;
  std::vector<int> range_stack_, range_;
  bool range_done_ = false;
  Transport tr_;
  std::vector<int64_t> scratch_, best_x_;
  std::vector<std::vector<int>> order_;
  bool fixed_counts_ = false;
  double best_obj_ = kInf;
  std::vector<Node> stack_;
  size_t top_ = 0;
  int64_t nodes_ = 0, flows_ = 0;
};

}  // namespace

JointSolveResult SolveJoint(const JointModel& model, const SolveOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  std::string err = model.Validate();
  if (err.empty()) err = options.Validate();
  if (!err.empty()) throw std::invalid_argument(err);
  JointSearch search(model, options);
  JointSolveResult res = search.Run();
  res.solve_us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace fogslam_offload
