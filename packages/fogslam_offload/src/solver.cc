// Branch-and-bound over the makespan (and, after resampling, the migration time).
//
// Why this is exact (docs/offload.md has the long form): every split x has a makespan
// t(x) = max_k T_k x_k that is a lattice point n*T_k, and a migration time that is a lattice
// point n*M_k. Fix upper limits (t, m) on both: what remains is
//   min sum_k W_k x_k  s.t. sum_k x_k = N,  lo_k(m) <= x_k <= hi_k(t, m)
// (a box per tier and one equality), which "cheapest tier first" solves exactly in
// integers. Call its value G(t, m); it can only fall as t or m grow. So over a box
// [a1, b1] x [a2, b2] of limits every split costs at least G(b1, b2) + rho*(a1 + a2): that
// is the node bound. The greedy split at (b1, b2) is feasible, so it also gives an
// incumbent, and when its own makespan and migration are <= (a1, a2) it is optimal for
// the whole box. Otherwise the box is halved on the lattice and both halves are searched.
//
// With per-step fixed terms F_k (charged when x_k > 0; docs/offload.md "Per-step terms")
// the same search runs once per subset S of the tiers, charging F_k for every k in S
// whether or not it gets a particle: the lattice points become F_k + n*T_k and the argument
// above holds unchanged. Each subset's value over-states splits with a smaller support
// and is exact at S = support, so the best over all subsets is the optimum.
#include "fogslam_offload/solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "fogslam_offload/json.h"

namespace fogslam_offload {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int64_t kUnbounded = std::numeric_limits<int64_t>::max() / 4;

struct Box {
  double a1, b1;  // makespan limits, both lattice points of the T_k
  double a2, b2;  // migration limits, both lattice points of the M_k
  // The greedy split at (b1, b2) when the parent already computed it (an upper half keeps
  // its parent's top corner): its cost, makespan and migration time.
  bool top_known = false;
  double top_cost = 0, top_time = 0, top_move = 0;
};

// Everything one solve needs; kept per thread so that a solve allocates nothing after the
// first one of its size.
struct Workspace {
  int k = 0;
  int64_t n = 0;
  bool migrating = false;
  std::vector<int> order;  // tiers by (cost, index)
  // fixed: F_k of the tiers in the subset being solved, 0 for the others (their cap is 0).
  // move_in / move_out: migration time per particle joining / leaving each tier.
  std::vector<double> time, fixed, cost, move_in, move_out, inv_time, inv_in, inv_out, zero;
  std::vector<int64_t> cap, current, max_in, max_out;
  std::vector<int64_t> x, lo, hi, best;
  std::vector<Box> stack;

  void Resize(int tiers) {
    k = tiers;
    for (auto* v : {&time, &fixed, &cost, &move_in, &move_out, &inv_time, &inv_in, &inv_out, &zero})
      v->assign(tiers, 0.0);
    for (auto* v : {&cap, &current, &max_in, &max_out, &x, &lo, &hi, &best}) v->assign(tiers, 0);
    order.resize(tiers);
  }

  // Largest n <= cap with fixed + double(n) * coef <= t, for coef > 0 and t >= fixed;
  // `inv` is 1 / coef. Same result as LargestAffineCount (the estimate is settled on the
  // time itself), but a multiplication instead of a division. With fixed = 0 (the paper's
  // model) the time is exactly double(n) * coef.
  static int64_t Count(double fixed, double coef, double inv, double t, int64_t cap) {
    const double q = (t - fixed) * inv;
    if (q >= static_cast<double>(cap) + 1.0) return cap;
    int64_t n = static_cast<int64_t>(q);
    if (n > cap) n = cap;
    while (n < cap && fixed + static_cast<double>(n + 1) * coef <= t) ++n;
    while (n > 0 && fixed + static_cast<double>(n) * coef > t) --n;
    return n;
  }

  // The largest lattice point fixed[i] + n*coef[i] <= t (n in [0, limit[i]]; 0 is always
  // one) into *floor and the smallest one > t (+inf if none) into *next. Both in one
  // pass: no lattice point lies in (*floor, t], so the counts at t are the counts at
  // *floor. A tier with limit 0 and no fixed time has only the point 0.
  static void FloorNext(const std::vector<double>& coef, const std::vector<double>& inv,
                        const std::vector<double>& fixed, const std::vector<int64_t>& limit,
                        double t, double* floor, double* next) {
    double f = 0.0, nx = kInf;
    for (size_t i = 0; i < coef.size(); ++i) {
      const double base = fixed[i];
      if (coef[i] <= 0 || limit[i] <= 0) {
        if (base <= 0) continue;
        if (base <= t) {
          f = std::max(f, base);
        } else {
          nx = std::min(nx, base);
        }
        continue;
      }
      if (t < base) {
        nx = std::min(nx, base);
        continue;
      }
      const int64_t c = Count(base, coef[i], inv[i], t, limit[i]);
      f = std::max(f, base + static_cast<double>(c) * coef[i]);
      if (c < limit[i]) nx = std::min(nx, base + static_cast<double>(c + 1) * coef[i]);
    }
    *floor = f;
    *next = nx;
  }

  // The cheapest split with makespan <= t and migration <= m, into x. False if none.
  // The makespan of a subset's split charges F_k of every tier in the subset, so no split
  // has one below the largest of them.
  bool Greedy(double t, double m) {
    int64_t sum_lo = 0, sum_hi = 0;
    for (int i = 0; i < k; ++i) {
      int64_t l = 0;
      int64_t h = cap[i];
      if (t < kInf) {
        if (t < fixed[i]) return false;
        if (time[i] > 0) h = Count(fixed[i], time[i], inv_time[i], t, h);
      }
      if (migrating) {
        const int64_t in = (move_in[i] > 0 && m < kInf)
                               ? Count(0.0, move_in[i], inv_in[i], m, max_in[i])
                               : kUnbounded;
        const int64_t out = (move_out[i] > 0 && m < kInf)
                                ? Count(0.0, move_out[i], inv_out[i], m, max_out[i])
                                : kUnbounded;
        l = std::max<int64_t>(0, current[i] - out);
        h = std::min(h, current[i] + in);
        if (l > h) return false;
      }
      lo[i] = l;
      hi[i] = h;
      sum_lo += l;
      sum_hi += h;
    }
    if (sum_lo > n || sum_hi < n) return false;
    int64_t rest = n - sum_lo;
    for (int i = 0; i < k; ++i) x[i] = lo[i];
    for (int j = 0; j < k && rest > 0; ++j) {
      const int i = order[j];
      const int64_t add = std::min(hi[i] - lo[i], rest);
      x[i] += add;
      rest -= add;
    }
    return true;
  }

  double Cost(const std::vector<int64_t>& s) const {
    double c = 0.0;
    for (int i = 0; i < k; ++i) c += cost[i] * static_cast<double>(s[i]);
    return c;
  }
  // The subset's makespan: every tier in it is charged F_k, even one left empty (a
  // smaller subset holds that split at its true makespan).
  double Makespan(const std::vector<int64_t>& s) const {
    double t = 0.0;
    for (int i = 0; i < k; ++i) t = std::max(t, fixed[i] + static_cast<double>(s[i]) * time[i]);
    return t;
  }
  double MigrationTime(const std::vector<int64_t>& s) const {
    if (!migrating) return 0.0;
    double t = 0.0;
    for (int i = 0; i < k; ++i) {
      const double c = s[i] > current[i] ? static_cast<double>(s[i] - current[i]) * move_in[i]
                                         : static_cast<double>(current[i] - s[i]) * move_out[i];
      t = std::max(t, c);
    }
    return t;
  }

  // FloorNext over the migration times' lattice: n * move_in[i] (n <= max_in[i]) and
  // n * move_out[i] (n <= max_out[i]) of every tier.
  void MoveFloorNext(double t, double* floor, double* next) const {
    double f1, n1, f2, n2;
    FloorNext(move_in, inv_in, zero, max_in, t, &f1, &n1);
    FloorNext(move_out, inv_out, zero, max_out, t, &f2, &n2);
    *floor = std::max(f1, f2);
    *next = std::min(n1, n2);
  }
};

Workspace& ThreadWorkspace() {
  thread_local Workspace ws;
  return ws;
}

}  // namespace

const char* SolveStatusName(SolveStatus status) {
  switch (status) {
    case SolveStatus::kOptimal:
      return "optimal";
    case SolveStatus::kInfeasible:
      return "infeasible";
    case SolveStatus::kLimit:
      return "limit";
  }
  return "?";
}

std::string SolveOptions::Validate() const {
  if (node_limit < 1) return "node_limit must be >= 1, got " + std::to_string(node_limit);
  if (!std::isfinite(relative_tolerance) || relative_tolerance < 0 || relative_tolerance > 1e-3) {
    std::ostringstream s;
    s << "relative_tolerance must be in [0, 1e-3], got " << relative_tolerance;
    return s.str();
  }
  return "";
}

std::string Migration::Validate(const Model& model) const {
  const size_t k = model.tiers.size();
  if (current.size() != k) {
    return "migration.current has " + std::to_string(current.size()) + " entries, the model " +
           std::to_string(k) + " tiers";
  }
  if (migrate_s.size() != k) {
    return "migration.migrate_s has " + std::to_string(migrate_s.size()) + " entries, the model " +
           std::to_string(k) + " tiers";
  }
  if (!migrate_out_s.empty() && migrate_out_s.size() != k) {
    return "migration.migrate_out_s has " + std::to_string(migrate_out_s.size()) +
           " entries, the model " + std::to_string(k) + " tiers (or leave it empty)";
  }
  for (size_t i = 0; i < k; ++i) {
    if (current[i] < 0 || current[i] > 1000000000) {
      return "migration.current[" + std::to_string(i) + "] must be in [0, 1e9], got " +
             std::to_string(current[i]);
    }
    if (!std::isfinite(migrate_s[i]) || migrate_s[i] < 0) {
      std::ostringstream s;
      s << "migration.migrate_s[" << i << "] must be finite and >= 0, got " << migrate_s[i];
      return s.str();
    }
    if (!migrate_out_s.empty() && (!std::isfinite(migrate_out_s[i]) || migrate_out_s[i] < 0)) {
      std::ostringstream s;
      s << "migration.migrate_out_s[" << i << "] must be finite and >= 0, got " << migrate_out_s[i];
      return s.str();
    }
  }
  return "";
}

namespace {

// The best split of one subset's problem (see SolveSubset).
struct SubsetBest {
  bool found = false;
  bool limited = false;
  std::vector<int64_t> x;
  double cost = 0, time = 0, move = 0, obj = 0;
  int64_t nodes = 0;
};

// Branch-and-bound over the makespan and migration limits for the workspace as set up:
// ws.cap, ws.fixed (the subset's tiers; the others have cap 0 and fixed 0), ws.n.
// The makespan of a split is max_k fixed_k + x_k time_k over every tier of the subset.
SubsetBest SolveSubset(Workspace& ws, double rho, double rel, int64_t node_limit) {
  SubsetBest out;
  // Root: the cheapest split with no time limit. Nothing with a makespan beyond
  // t_sat + m_sat can beat it (its cost cannot be lower, its time is higher).
  if (!ws.Greedy(kInf, kInf)) return out;
  out.found = true;
  ws.best = ws.x;
  double best_cost = ws.Cost(ws.x);
  double best_time = ws.Makespan(ws.x);
  double best_move = ws.MigrationTime(ws.x);
  double best_obj = best_cost + rho * best_time + rho * best_move;
  int64_t nodes = 1;
  const double horizon = best_time + best_move;
  ws.stack.clear();
  double top1, top2, unused;
  Workspace::FloorNext(ws.time, ws.inv_time, ws.fixed, ws.cap, horizon, &top1, &unused);
  ws.MoveFloorNext(horizon, &top2, &unused);
  Box root{0.0, top1, 0.0, ws.migrating ? top2 : 0.0};
  ws.stack.push_back(root);
  bool limited = false;
  while (!ws.stack.empty()) {
    if (nodes >= node_limit) {
      limited = true;
      break;
    }
    const Box box = ws.stack.back();
    ws.stack.pop_back();
    ++nodes;
    double cost, time, move;
    if (box.top_known) {
      cost = box.top_cost;
      time = box.top_time;
      move = box.top_move;
    } else {
      if (!ws.Greedy(box.b1, box.b2)) continue;  // nothing fits even at the top corner
      cost = ws.Cost(ws.x);
      time = ws.Makespan(ws.x);
      move = ws.MigrationTime(ws.x);
      const double obj = cost + rho * time + rho * move;
      const double tol_new = rel * std::fabs(best_obj);
      if (obj < best_obj - tol_new || (obj <= best_obj + tol_new && time < best_time)) {
        ws.best = ws.x;
        best_cost = cost;
        best_time = time;
        best_move = move;
        best_obj = obj;
      }
    }
    // Whether a box with lower corner (a1, a2) and this top-corner split can still hold
    // something better than the incumbent (or an equal one with a smaller makespan).
    auto open = [&](double a1, double a2) {
      if (time <= a1 && move <= a2) return false;  // the top split is optimal in the box
      const double bound = cost + rho * (a1 + a2);
      const double tol = rel * std::fabs(best_obj);
      if (bound > best_obj + tol) return false;
      return !(bound >= best_obj - tol && a1 >= best_time);
    };
    if (!open(box.a1, box.a2)) continue;
    const bool split_time = time > box.a1 && (move <= box.a2 || box.b1 - box.a1 >= box.b2 - box.a2);
    Box upper = box, lower = box;
    if (split_time) {
      const double mid = box.a1 + (box.b1 - box.a1) / 2;
      double f, next;
      Workspace::FloorNext(ws.time, ws.inv_time, ws.fixed, ws.cap, mid, &f, &next);
      // Adjacent lattice points can round mid onto the top; both halves must shrink.
      if (f >= box.b1)
        Workspace::FloorNext(ws.time, ws.inv_time, ws.fixed, ws.cap, box.a1, &f, &next);
      upper.a1 = next;
      lower.b1 = f;
    } else {
      const double mid = box.a2 + (box.b2 - box.a2) / 2;
      double f, next;
      ws.MoveFloorNext(mid, &f, &next);
      if (f >= box.b2) ws.MoveFloorNext(box.a2, &f, &next);
      upper.a2 = next;
      lower.b2 = f;
    }
    lower.top_known = false;
    // The upper half has the same top corner, hence the same greedy split: bound it now.
    if (open(upper.a1, upper.a2)) {
      upper.top_known = true;
      upper.top_cost = cost;
      upper.top_time = time;
      upper.top_move = move;
      ws.stack.push_back(upper);
    }
    ws.stack.push_back(lower);
  }
  out.limited = limited;
  out.x = ws.best;
  out.cost = best_cost;
  out.time = best_time;
  out.move = best_move;
  out.obj = best_obj;
  out.nodes = nodes;
  return out;
}

}  // namespace

SolveResult Solve(const Model& model, const SolveOptions& options, const Migration* migration) {
  const auto start = std::chrono::steady_clock::now();
  std::string err = options.Validate();
  if (!err.empty()) throw std::invalid_argument(err);
  if (!(err = model.Validate()).empty()) throw std::invalid_argument(err);
  if (migration != nullptr && !(err = migration->Validate(model)).empty()) {
    throw std::invalid_argument(err);
  }
  const int k = static_cast<int>(model.tiers.size());
  Workspace& ws = ThreadWorkspace();
  ws.Resize(k);
  ws.n = model.particles;
  ws.migrating = migration != nullptr;
  std::vector<int64_t> full_cap(k);
  int64_t total_cap = 0;
  for (int i = 0; i < k; ++i) {
    ws.time[i] = model.tiers[i].time_s;
    ws.inv_time[i] = ws.time[i] > 0 ? 1.0 / ws.time[i] : 0.0;
    ws.cost[i] = model.tiers[i].cost;
    full_cap[i] = TierCapacity(model, i);
    total_cap += full_cap[i];
    ws.order[i] = i;
  }
  // Insertion sort by (cost, index): stable, so equal costs keep the lower index first.
  for (int i = 1; i < k; ++i) {
    const int v = ws.order[i];
    int j = i - 1;
    while (j >= 0 && ws.cost[ws.order[j]] > ws.cost[v]) {
      ws.order[j + 1] = ws.order[j];
      --j;
    }
    ws.order[j + 1] = v;
  }

  SolveResult result;
  // Feasibility is monotone in N (every constraint caps a tier from above), and N fits
  // iff N <= sum of the capacities; so the largest feasible N is min(X, sum).
  if (total_cap < ws.n) {
    if (model.min_particles && total_cap >= *model.min_particles) {
      ws.n = total_cap;
      result.degraded = true;
    } else {
      result.status = SolveStatus::kInfeasible;
      result.solve_us =
          std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start)
              .count();
      return result;
    }
  }
  if (ws.migrating) {
    for (int i = 0; i < k; ++i) {
      ws.current[i] = model.tiers[i].available ? migration->current[i] : 0;
      ws.move_in[i] = migration->migrate_s[i];
      ws.move_out[i] =
          migration->migrate_out_s.empty() ? migration->migrate_s[i] : migration->migrate_out_s[i];
      ws.inv_in[i] = ws.move_in[i] > 0 ? 1.0 / ws.move_in[i] : 0.0;
      ws.inv_out[i] = ws.move_out[i] > 0 ? 1.0 / ws.move_out[i] : 0.0;
    }
  }

  const double rho = model.rho;
  const double rel = options.relative_tolerance;
  // Without fixed terms (the paper's model) one search over every tier. With them
  // (docs/offload.md, "Per-step terms") one search per subset S of the tiers that can
  // hold a particle, each charging F_k for every k in S: that over-states a split whose
  // support is smaller than S and is exact for S = its support, so the best over all
  // subsets is the optimum of the model.
  std::vector<uint32_t> subsets;
  if (!HasFixedTerms(model) || ws.n == 0) {
    // 0 stands for "every tier, no fixed terms" (exact for the empty split too).
    subsets.push_back(0);
  } else {
    if (k > 20) throw std::invalid_argument("offload solver: fixed terms with more than 20 tiers");
    uint32_t usable = 0;
    for (int i = 0; i < k; ++i)
      if (full_cap[i] >= 1) usable |= 1u << i;
    for (uint32_t s = 1; s < (1u << k); ++s) {
      if ((s & ~usable) != 0) continue;
      int64_t cap = 0;
      for (int i = 0; i < k; ++i)
        if (s & (1u << i)) cap += full_cap[i];
      if (cap >= ws.n) subsets.push_back(s);
    }
  }
  SubsetBest best;
  int64_t nodes = 0;
  bool limited = false;
  for (const uint32_t s : subsets) {
    for (int i = 0; i < k; ++i) {
      const bool in = s == 0 || (s & (1u << i));
      ws.cap[i] = in ? full_cap[i] : 0;
      ws.fixed[i] = s != 0 ? (in ? model.tiers[i].fixed_s : 0.0) : 0.0;
      if (ws.migrating) {
        ws.max_in[i] = std::max<int64_t>(0, ws.cap[i] - ws.current[i]);
        ws.max_out[i] = ws.current[i];
      }
    }
    const int64_t budget = std::max<int64_t>(1, options.node_limit - nodes);
    SubsetBest r = SolveSubset(ws, rho, rel, budget);
    nodes += r.nodes;
    if (!r.found) continue;
    limited = limited || r.limited;
    if (s != 0) {
      // The split's true makespan: a tier of S left empty costs nothing.
      r.time = SplitMakespan(model, r.x);
      r.obj = r.cost + rho * r.time + rho * r.move;
    }
    const double tol = rel * std::fabs(best.obj);
    if (!best.found || r.obj < best.obj - tol || (r.obj <= best.obj + tol && r.time < best.time))
      best = r;
    if (nodes >= options.node_limit) {
      limited = true;
      break;
    }
  }
  if (!best.found) {
    // Unreachable for a valid N: the caps alone admit a split.
    throw std::logic_error("offload solver: no split within the capacities");
  }
  result.status = limited ? SolveStatus::kLimit : SolveStatus::kOptimal;
  result.particles = ws.n;
  result.x = best.x;
  result.cost = best.cost;
  result.makespan_s = best.time;
  result.migration_s = best.move;
  result.objective = best.obj;
  result.nodes = nodes;
  result.solve_us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
  return result;
}

std::string SolveResultToJson(const SolveResult& r) {
  std::ostringstream s;
  s << "{\"status\": " << JsonQuote(SolveStatusName(r.status)) << ", \"x\": ";
  const bool has_split = r.status != SolveStatus::kInfeasible;
  if (has_split) {
    s << "[";
    for (size_t i = 0; i < r.x.size(); ++i) s << (i ? ", " : "") << r.x[i];
    s << "]";
  } else {
    s << "null";
  }
  s << ", \"particles\": " << r.particles;
  s << ", \"objective\": " << (has_split ? JsonNumber(r.objective) : "null");
  s << ", \"makespan_s\": " << (has_split ? JsonNumber(r.makespan_s) : "null");
  s << ", \"nodes\": " << r.nodes << ", \"solve_us\": " << JsonNumber(r.solve_us) << "}";
  return s.str();
}

}  // namespace fogslam_offload
