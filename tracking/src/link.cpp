// Crocker–Grier linking frame by frame (see link.h for the algorithm and what is fatal).
#include "biax/tracking/link.h"

#include <algorithm>
#include <map>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <spdlog/spdlog.h>

#include "biax/common/error.h"
#include "link_internal.h"

namespace biax::tracking {
namespace {

// A uniform grid over a set of points (compressed rows: cell -> point indices). The cell size
// is at least `min_cell` (so a radius-min_cell query needs only the 3 x 3 cells around it) and
// at least sqrt(area / n), so the grid never has many more cells than points.
class PointGrid {
 public:
  PointGrid(const std::vector<double>& xs, const std::vector<double>& ys, double min_cell) {
    const std::size_t n = xs.size();
    if (n == 0) return;
    x0_ = *std::min_element(xs.begin(), xs.end());
    y0_ = *std::min_element(ys.begin(), ys.end());
    const double x1 = *std::max_element(xs.begin(), xs.end());
    const double y1 = *std::max_element(ys.begin(), ys.end());
    const double area = std::max(x1 - x0_, 1.0) * std::max(y1 - y0_, 1.0);
    // At most 2^20 cells a side, whatever the coordinates (fuzzing found x = 1.9e96, whose cell
    // index overflowed an int).
    constexpr double kMaxCellsPerSide = 1 << 20;
    cell_ = std::max({min_cell, std::sqrt(area / static_cast<double>(n)), (x1 - x0_) / kMaxCellsPerSide,
                      (y1 - y0_) / kMaxCellsPerSide});
    nx_ = static_cast<int>((x1 - x0_) / cell_) + 1;
    ny_ = static_cast<int>((y1 - y0_) / cell_) + 1;
    start_.assign(static_cast<std::size_t>(nx_) * ny_ + 1, 0);
    std::vector<int> cell_of(n);
    for (std::size_t i = 0; i < n; ++i) {
      cell_of[i] = cell_index(cell_x(xs[i]), cell_y(ys[i]));
      ++start_[cell_of[i] + 1];
    }
    std::partial_sum(start_.begin(), start_.end(), start_.begin());
    items_.resize(n);
    std::vector<int> fill(start_.begin(), start_.end() - 1);
    for (std::size_t i = 0; i < n; ++i) items_[fill[cell_of[i]]++] = static_cast<int>(i);
  }

  // Calls f(index) for every point in the cells that can hold points within `cell_` of (x, y).
  template <class F>
  void for_each_near(double x, double y, F&& f) const {
    for_each_slot_near(x, y, [&](int slot) { f(items_[slot]); });
  }
  // The same cells, passing each point's slot: its place in the cell-sorted order (items()[slot]
  // is its index). Data laid out by slot is read in runs, not at random.
  template <class F>
  void for_each_slot_near(double x, double y, F&& f) const {
    if (items_.empty()) return;
    // Clamped in double before the cast: a query far outside the grid visits no cell.
    const int cx = static_cast<int>(std::clamp(std::floor((x - x0_) / cell_), -2.0, static_cast<double>(nx_) + 1));
    const int cy = static_cast<int>(std::clamp(std::floor((y - y0_) / cell_), -2.0, static_cast<double>(ny_) + 1));
    for (int j = std::max(cy - 1, 0); j <= std::min(cy + 1, ny_ - 1); ++j)
      for (int i = std::max(cx - 1, 0); i <= std::min(cx + 1, nx_ - 1); ++i) {
        const int c = cell_index(i, j);
        for (int k = start_[c]; k < start_[c + 1]; ++k) f(k);
      }
  }
  const std::vector<int>& items() const { return items_; }
  double cell() const { return cell_; }

 private:
  int cell_x(double x) const { return static_cast<int>(std::clamp((x - x0_) / cell_, 0.0, nx_ - 1.0)); }
  int cell_y(double y) const { return static_cast<int>(std::clamp((y - y0_) / cell_, 0.0, ny_ - 1.0)); }
  int cell_index(int i, int j) const { return j * nx_ + i; }
  double x0_ = 0, y0_ = 0, cell_ = 1;
  int nx_ = 0, ny_ = 0;
  std::vector<int> start_, items_;
};

double median(std::vector<double>& v) {
  const std::size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  double m = v[mid];
  if (v.size() % 2 == 0) m = 0.5 * (m + *std::max_element(v.begin(), v.begin() + mid));
  return m;
}

struct Track {
  long long id = 0;
  double x = 0, y = 0;          // last position, px
  long long last_frame = 0;     // frame number of the last position
  long long last_step = 0;      // step index of the last position
  double vx = 0, vy = 0;        // px per frame number, valid when has_velocity
  bool has_velocity = false;
};

// Union-find over tracks [0, T) and points [T, T + P) of one frame step.
struct DisjointSets {
  std::vector<int> parent;
  explicit DisjointSets(int n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  }
  void unite(int a, int b) { parent[find(a)] = find(b); }
};


constexpr int kMaxBootstrapPasses = 8;

// Mode of the displacements from the live tracks' last positions to this frame's points within
// `window` px: a 2D histogram with bins of search_range / 2, then the mean of the displacements
// within search_range / 2 of the winning bin's centre. False when there are no pairs. (Per frame
// number: the displacement is divided by the frame gap of each track.)
bool estimate_drift(const std::vector<Track>& tracks, const std::vector<int>& live,
                    const std::vector<double>& px, const std::vector<double>& py, double window,
                    double search_range, long long frame, double* vx, double* vy) {
  const double bin = 0.5 * search_range;
  const int half = static_cast<int>(std::ceil(window / bin));
  const int side = 2 * half + 1;
  std::vector<int> votes(static_cast<std::size_t>(side) * side, 0);
  const PointGrid grid(px, py, window);
  std::vector<std::pair<double, double>> pairs;
  for (int t : live) {
    const Track& tr = tracks[t];
    if (tr.has_velocity) continue;
    const double dt = static_cast<double>(frame - tr.last_frame);
    grid.for_each_near(tr.x, tr.y, [&](int j) {
      const double dx = px[j] - tr.x, dy = py[j] - tr.y;
      if (dx * dx + dy * dy > window * window) return;
      pairs.push_back({dx / dt, dy / dt});
      const int i = static_cast<int>(std::lround(dx / bin)) + half, k = static_cast<int>(std::lround(dy / bin)) + half;
      if (i >= 0 && i < side && k >= 0 && k < side) ++votes[static_cast<std::size_t>(k) * side + i];
    });
  }
  if (pairs.empty()) return false;
  const auto best = std::max_element(votes.begin(), votes.end()) - votes.begin();
  const double cx = (best % side - half) * bin, cy = (best / side - half) * bin;
  double sx = 0, sy = 0;
  int n = 0;
  for (const auto& [dx, dy] : pairs)
    if (std::abs(dx - cx) <= bin && std::abs(dy - cy) <= bin) sx += dx, sy += dy, ++n;
  if (n == 0) return false;
  *vx = sx / n;
  *vy = sy / n;
  return true;
}

// What one solve of a frame step met. A bootstrap step solves several times and keeps the
// statistics of the solve whose matching it accepts, so these are per solve, not per step.
struct StepStats {
  long long bonds = 0;               // candidate (track, point) pairs within the search range
  long long subnets = 0;             // connected subnetworks of the bonds
  long long trivial_subnets = 0;     // one track, one candidate: linked without a solver
  long long exact_subnets = 0;       // solved by enumeration
  long long assignment_subnets = 0;  // solved by the assignment solver
  long long largest_subnet_tracks = 0;
};

// Every (track, point) pair within the search range of the track's prediction (tx, ty). Fails
// when the mean count per track shows a search range above the particle spacing: the subnets
// would be all-against-all and the matching a guess. Below 4 tracks the mean says nothing about
// the spacing, so it is not checked.
std::vector<SubnetBond> candidate_bonds(const std::vector<double>& tx, const std::vector<double>& ty,
                                        const std::vector<double>& px, const std::vector<double>& py,
                                        const LinkOptions& options, long long frame) {
  const int n_tracks = static_cast<int>(tx.size()), n_points = static_cast<int>(px.size());
  const double R = options.search_range_px, R2 = R * R;
  std::vector<SubnetBond> bonds;
  if (n_tracks == 0 || n_points == 0) return bonds;
  const PointGrid grid(px, py, R);
  // The points in the grid's cell order, read in runs (see predict).
  const std::vector<int>& slot_item = grid.items();
  std::vector<double> sx(slot_item.size()), sy(slot_item.size());
  for (std::size_t s = 0; s < slot_item.size(); ++s) sx[s] = px[slot_item[s]], sy[s] = py[slot_item[s]];
  for (int k = 0; k < n_tracks; ++k)
    grid.for_each_slot_near(tx[k], ty[k], [&](int s) {
      const double dx = sx[s] - tx[k], dy = sy[s] - ty[k];
      const double d2 = dx * dx + dy * dy;
      if (d2 <= R2) bonds.push_back({k, slot_item[s], d2});
    });
  const double mean = static_cast<double>(bonds.size()) / n_tracks;
  if (mean > options.max_mean_candidates && n_tracks >= 4)
    throw Error("link.search_range_px: " + format_number(R) + " px gives " + format_number(mean, 3) +
                " candidate points per track in frame " + std::to_string(frame) +
                " (more than link.max_mean_candidates = " + format_number(options.max_mean_candidates) +
                "); expected a search range below the particle spacing");
  return bonds;
}

// The matched point per track (-1: none) minimising the total squared displacement. Tracks and
// points that share no bond cannot affect each other's choice, so each connected subnetwork is
// solved alone, renumbered locally, by the cheapest solver that is exact for its size.
std::vector<int> solve_subnets(const std::vector<SubnetBond>& bonds, int n_tracks, int n_points,
                               const LinkOptions& options, StepStats* stats) {
  const double R2 = options.search_range_px * options.search_range_px;
  std::vector<int> match(n_tracks, -1);
  if (bonds.empty()) return match;
  DisjointSets sets(n_tracks + n_points);
  for (const SubnetBond& b : bonds) sets.unite(b.track, n_tracks + b.point);
  std::vector<int> root_of_bond(bonds.size());
  for (std::size_t b = 0; b < bonds.size(); ++b) root_of_bond[b] = sets.find(bonds[b].track);
  // Grouped by subnet; inside one, bonds keep their order (std::sort is not stable), which fixes
  // the local numbering and so which of two equal-cost matchings the solvers return.
  std::vector<std::size_t> bond_order(bonds.size());
  std::iota(bond_order.begin(), bond_order.end(), 0);
  std::sort(bond_order.begin(), bond_order.end(), [&](std::size_t a, std::size_t b) {
    return root_of_bond[a] != root_of_bond[b] ? root_of_bond[a] < root_of_bond[b] : a < b;
  });
  std::vector<int> local_track(n_tracks, -1), local_point(n_points, -1);
  std::vector<int> global_track, global_point;
  std::vector<SubnetBond> sub;
  for (std::size_t s = 0; s < bond_order.size();) {
    std::size_t e = s;
    while (e < bond_order.size() && root_of_bond[bond_order[e]] == root_of_bond[bond_order[s]]) ++e;
    global_track.clear();
    global_point.clear();
    sub.clear();
    for (std::size_t q = s; q < e; ++q) {
      const SubnetBond& b = bonds[bond_order[q]];
      if (local_track[b.track] < 0) {
        local_track[b.track] = static_cast<int>(global_track.size());
        global_track.push_back(b.track);
      }
      if (local_point[b.point] < 0) {
        local_point[b.point] = static_cast<int>(global_point.size());
        global_point.push_back(b.point);
      }
      sub.push_back({local_track[b.track], local_point[b.point], b.cost});
    }
    const int nt = static_cast<int>(global_track.size());
    const int np = static_cast<int>(global_point.size());
    ++stats->subnets;
    stats->largest_subnet_tracks = std::max<long long>(stats->largest_subnet_tracks, nt);
    std::vector<int> local_match;
    if (sub.size() == 1) {
      ++stats->trivial_subnets;
      local_match = {0};  // cost d^2 <= R^2 = cost of not linking
    } else if (nt <= options.max_exact_subnet_tracks) {
      ++stats->exact_subnets;
      local_match = solve_subnet_exact(nt, np, sub, R2);
    } else {
      ++stats->assignment_subnets;
      local_match = solve_subnet_assignment(nt, np, sub, R2);
    }
    for (int k = 0; k < nt; ++k)
      if (local_match[k] >= 0) match[global_track[k]] = global_point[local_match[k]];
    for (int t : global_track) local_track[t] = -1;
    for (int p : global_point) local_point[p] = -1;
    s = e;
  }
  return match;
}

// One solve of a frame step: the predictions (tx, ty) against the points (px, py).
std::vector<int> solve_step(const std::vector<double>& tx, const std::vector<double>& ty,
                            const std::vector<double>& px, const std::vector<double>& py,
                            const LinkOptions& options, long long frame, StepStats* stats) {
  const std::vector<SubnetBond> bonds = candidate_bonds(tx, ty, px, py, options, frame);
  stats->bonds = static_cast<long long>(bonds.size());
  return solve_subnets(bonds, static_cast<int>(tx.size()), static_cast<int>(px.size()), options, stats);
}

long long count_links(const std::vector<int>& match) {
  return std::count_if(match.begin(), match.end(), [](int j) { return j >= 0; });
}

// The state carried from frame to frame (trackpy's Linker): every track ever started and the
// live ones, plus the working arrays of the step being linked. One step is
//   forget_expired -> predict_initial -> solve_step -> [bootstrap] -> record -> apply_links,
// each stage free to be read, and changed, alone.
class Linker {
 public:
  explicit Linker(const LinkOptions& options)
      : options_(options),
        neighbour_radius_(options.neighbour_radius_px > 0 ? options.neighbour_radius_px
                                                          : 5 * options.search_range_px) {}

  // Links the points (px, py) of `frame`, the `step`-th frame of the sequence; returns the track
  // id of each point.
  std::vector<long long> link_frame(long long frame, long long step, std::vector<double> px,
                                    std::vector<double> py) {
    frame_ = frame;
    step_ = step;
    px_ = std::move(px);
    py_ = std::move(py);
    ++summary_.frames;
    if (!px_.empty() && non_empty_frames_++ == 0)
      summary_.first_frame_points = static_cast<long long>(px_.size());
    forget_expired();
    predict_initial();
    StepStats stats;
    std::vector<int> match = solve_step(tx_, ty_, px_, py_, options_, frame_, &stats);
    const long long n_tracks = static_cast<long long>(live_.size());
    if (options_.predict && options_.bootstrap && n_tracks > 0 && with_own_velocity_ * 2 < n_tracks)
      bootstrap(&match, &stats);
    record(stats);
    return apply_links(match);
  }

  // The summary of the whole sequence; throws when nothing linked where something could have.
  LinkSummary finish() {
    summary_.tracks = static_cast<long long>(tracks_.size());
    summary_.mean_candidates = live_sum_ > 0 ? static_cast<double>(candidate_sum_) / live_sum_ : 0.0;
    if (non_empty_frames_ >= 2 && summary_.links == 0)
      throw Error("link.search_range_px: no point linked to the previous frames with a search range of " +
                  format_number(options_.search_range_px) +
                  " px; expected a search range above the frame-to-frame displacement");
    return summary_;
  }

 private:
  // Memory counts frame steps, as trackpy's does, so a listed empty frame uses it up too.
  void forget_expired() {
    const long long oldest_step = step_ - 1 - options_.memory;
    live_.erase(std::remove_if(live_.begin(), live_.end(),
                               [&](int t) { return tracks_[t].last_step < oldest_step; }),
                live_.end());
  }

  // Each live track's own velocity where it has one (and prediction is on); the rest are
  // predicted from those by predict().
  void predict_initial() {
    const int n_tracks = static_cast<int>(live_.size());
    vx_.assign(n_tracks, 0.0);
    vy_.assign(n_tracks, 0.0);
    known_.assign(n_tracks, 0);
    tx_.resize(n_tracks);
    ty_.resize(n_tracks);
    with_own_velocity_ = 0;
    for (int k = 0; k < n_tracks; ++k) {
      const Track& tr = tracks_[live_[k]];
      if (options_.predict && tr.has_velocity) {
        vx_[k] = tr.vx;
        vy_[k] = tr.vy;
        known_[k] = 1;
        ++with_own_velocity_;
      }
    }
    if (options_.predict) {
      predict(known_);
    } else {
      for (int k = 0; k < n_tracks; ++k) tx_[k] = tracks_[live_[k]].x, ty_[k] = tracks_[live_[k]].y;
    }
  }

  // The predictions (tx_, ty_): a track with a velocity of its own moves with it; one without
  // takes the median of the `known` velocities within neighbour_radius_ (a deformation field is
  // smooth, so neighbours move alike), else their median over the frame (a common drift), else
  // zero. Velocities are per frame number, so a gap in the numbering scales the step.
  void predict(const std::vector<char>& known) {
    const int n_tracks = static_cast<int>(live_.size());
    std::vector<int> with_v;
    std::vector<double> wx, wy, a, b;
    for (int k = 0; k < n_tracks; ++k)
      if (known[k]) {
        with_v.push_back(k);
        wx.push_back(tracks_[live_[k]].x);
        wy.push_back(tracks_[live_[k]].y);
        a.push_back(vx_[k]);
        b.push_back(vy_[k]);
      }
    const double drift_vx = with_v.empty() ? 0.0 : median(a);
    const double drift_vy = with_v.empty() ? 0.0 : median(b);
    const PointGrid vgrid(wx, wy, neighbour_radius_);
    // Positions and velocities of the known tracks in the grid's cell order: the neighbour scan
    // below reads them in runs (reading them through tracks_ at random cost 2/3 of a 1 M-point link).
    const std::vector<int>& slot_item = vgrid.items();
    std::vector<double> sx(slot_item.size()), sy(slot_item.size()), svx(slot_item.size()), svy(slot_item.size());
    for (std::size_t s = 0; s < slot_item.size(); ++s) {
      const int i = slot_item[s];
      sx[s] = wx[i], sy[s] = wy[i], svx[s] = vx_[with_v[i]], svy[s] = vy_[with_v[i]];  // a, b are reordered by median()
    }
    std::vector<double> nvx, nvy;
    for (int k = 0; k < n_tracks; ++k) {
      const Track& tr = tracks_[live_[k]];
      double ux = vx_[k], uy = vy_[k];
      if (!tr.has_velocity) {
        ux = drift_vx;
        uy = drift_vy;
        nvx.clear();
        nvy.clear();
        vgrid.for_each_slot_near(tr.x, tr.y, [&](int s) {
          const double dx = sx[s] - tr.x, dy = sy[s] - tr.y;
          if (dx * dx + dy * dy <= neighbour_radius_ * neighbour_radius_) {
            nvx.push_back(svx[s]);
            nvy.push_back(svy[s]);
          }
        });
        if (!nvx.empty()) {
          ux = median(nvx);
          uy = median(nvy);
        }
      }
      const double dt = static_cast<double>(frame_ - tr.last_frame);
      tx_[k] = tr.x + ux * dt;
      ty_[k] = tr.y + uy * dt;
    }
  }

  // A velocity-less track that `match` links gets the velocity of that link, provisionally: it
  // then counts as known for its neighbours' predictions.
  void predict_from_matching(const std::vector<int>& match) {
    std::vector<char> provisional = known_;
    for (std::size_t k = 0; k < live_.size(); ++k) {
      const Track& tr = tracks_[live_[k]];
      if (tr.has_velocity || match[k] < 0) continue;
      const double dt = static_cast<double>(frame_ - tr.last_frame);
      vx_[k] = (px_[match[k]] - tr.x) / dt;
      vy_[k] = (py_[match[k]] - tr.y) / dt;
      provisional[k] = 1;
    }
    predict(provisional);
  }

  // Bootstrap (link.h): when most tracks have no velocity of their own (the first step, or a
  // sequence restarting), the displacements their neighbours just got predict them better than
  // zero motion. Re-link with those while more tracks link; each accepted re-link grows the
  // linked region by about a neighbour radius. Leaves the predictions of the accepted matching
  // in tx_, ty_, since the displacement statistics are measured from them.
  void bootstrap(std::vector<int>* match, StepStats* stats) {
    const long long n_tracks = static_cast<long long>(live_.size());
    long long best_links = count_links(*match);
    // Few links: maybe a drift larger than the search range, which no neighbour's link can
    // reveal, because there is none to start from.
    if (best_links * 2 < n_tracks - with_own_velocity_ && !px_.empty())
      try_drift(match, stats, &best_links);
    for (int pass = 0; pass < kMaxBootstrapPasses; ++pass) {
      predict_from_matching(*match);
      StepStats again_stats;
      std::vector<int> again = solve_step(tx_, ty_, px_, py_, options_, frame_, &again_stats);
      const long long links = count_links(again);
      if (links <= best_links) break;
      best_links = links;
      *match = std::move(again);
      *stats = again_stats;
      ++summary_.bootstrap_passes;
    }
    predict_from_matching(*match);
  }

  // Re-links the velocity-less tracks displaced by the mode of all track -> point displacements
  // within neighbour_radius_ (a sharp peak: every track votes for the same vector, while the
  // offsets to its neighbours spread over all directions); kept if more tracks link.
  void try_drift(std::vector<int>* match, StepStats* stats, long long* best_links) {
    double drift_x = 0, drift_y = 0;
    if (!estimate_drift(tracks_, live_, px_, py_, neighbour_radius_, options_.search_range_px, frame_,
                        &drift_x, &drift_y))
      return;
    const std::vector<double> sx = tx_, sy = ty_;
    for (std::size_t k = 0; k < live_.size(); ++k) {
      const Track& tr = tracks_[live_[k]];
      if (tr.has_velocity) continue;
      tx_[k] = tr.x + drift_x;
      ty_[k] = tr.y + drift_y;
    }
    StepStats drift_stats;
    std::vector<int> again = solve_step(tx_, ty_, px_, py_, options_, frame_, &drift_stats);
    if (count_links(again) > *best_links) {
      *best_links = count_links(again);
      *match = std::move(again);
      *stats = drift_stats;
      ++summary_.bootstrap_passes;
    } else {
      tx_ = sx;
      ty_ = sy;
    }
  }

  // The accepted solve's statistics into the summary. Candidates are averaged over steps with
  // both tracks and points only: elsewhere there was nothing to choose between.
  void record(const StepStats& stats) {
    summary_.subnets += stats.subnets;
    summary_.trivial_subnets += stats.trivial_subnets;
    summary_.exact_subnets += stats.exact_subnets;
    summary_.assignment_subnets += stats.assignment_subnets;
    summary_.largest_subnet_tracks = std::max(summary_.largest_subnet_tracks, stats.largest_subnet_tracks);
    if (!live_.empty() && !px_.empty()) {
      candidate_sum_ += stats.bonds;
      live_sum_ += static_cast<long long>(live_.size());
    }
  }

  // Linked tracks move to their points and take the velocity of the link; every point left
  // over starts a track (new ids in the frame's point order, so ids follow first appearance).
  std::vector<long long> apply_links(const std::vector<int>& match) {
    const int n_points = static_cast<int>(px_.size());
    std::vector<long long> ids(n_points, -1);
    std::vector<char> point_taken(n_points, 0);
    for (std::size_t k = 0; k < live_.size(); ++k) {
      const int j = match[k];
      if (j < 0) continue;
      Track& tr = tracks_[live_[k]];
      point_taken[j] = 1;
      const double dt = static_cast<double>(frame_ - tr.last_frame);
      const double dx = px_[j] - tx_[k], dy = py_[j] - ty_[k];
      summary_.total_squared_displacement_px2 += dx * dx + dy * dy;
      tr.vx = (px_[j] - tr.x) / dt;
      tr.vy = (py_[j] - tr.y) / dt;
      tr.has_velocity = true;
      if (tr.last_step < step_ - 1) ++summary_.memory_links;
      tr.x = px_[j];
      tr.y = py_[j];
      tr.last_frame = frame_;
      tr.last_step = step_;
      ids[j] = tr.id;
      ++summary_.links;
    }
    for (int j = 0; j < n_points; ++j) {
      if (point_taken[j]) continue;
      Track tr;
      tr.id = static_cast<long long>(tracks_.size());
      tr.x = px_[j];
      tr.y = py_[j];
      tr.last_frame = frame_;
      tr.last_step = step_;
      ids[j] = tr.id;
      tracks_.push_back(tr);
      live_.push_back(static_cast<int>(tr.id));
    }
    return ids;
  }

  const LinkOptions& options_;
  const double neighbour_radius_;
  std::vector<Track> tracks_;  // every track ever started; index == id
  std::vector<int> live_;      // indices of the tracks that may still link
  LinkSummary summary_;
  long long candidate_sum_ = 0, live_sum_ = 0, non_empty_frames_ = 0;

  // The step being linked; the per-track arrays are indexed like live_.
  long long frame_ = 0, step_ = 0;
  std::vector<double> px_, py_;  // this frame's points
  std::vector<double> tx_, ty_;  // predicted positions
  std::vector<double> vx_, vy_;  // the velocities behind them, px per frame number
  std::vector<char> known_;      // velocity of the track's own
  long long with_own_velocity_ = 0;
};

}  // namespace

void LinkOptions::validate(const std::string& source) const {
  if (!std::isfinite(search_range_px) || search_range_px <= 0)
    throw_input_error(source, "link.search_range_px",
                      "a finite distance > 0 px (the largest displacement between frames), got " +
                          format_number(search_range_px));
  if (memory < 0)
    throw_input_error(source, "link.memory", "frames >= 0, got " + std::to_string(memory));
  if (!std::isfinite(neighbour_radius_px) || neighbour_radius_px < 0)
    throw_input_error(source, "link.neighbour_radius_px", "px >= 0 (0: 5 x search range)");
  if (max_exact_subnet_tracks < 1)
    throw_input_error(source, "link.max_exact_subnet_tracks", "an integer >= 1");
  if (!(max_mean_candidates > 0)) throw_input_error(source, "link.max_mean_candidates", "a number > 0");
}

namespace {

// Before any bond is built: the candidates a track would have on average if each frame's points
// were spread evenly over their bounding box, n pi R^2 / area. Above max_mean_candidates the
// search range is far above the spacing and the subnets would join half the frame (1 M points,
// 24 candidates each, once ran past a minute and 1 GB): refused in milliseconds instead. Points
// clustered inside their box have more neighbours than this estimate; candidate_bonds then
// checks the real count.
void check_density(const std::vector<LinkPoint>& points, const LinkOptions& options) {
  struct Box {
    double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
    std::size_t n = 0;
  };
  std::map<long long, Box> boxes;
  auto it = boxes.end();
  for (const LinkPoint& p : points) {
    if (it == boxes.end() || it->first != p.frame) it = boxes.try_emplace(p.frame).first;  // frames come in runs
    Box& b = it->second;
    b.x0 = std::min(b.x0, p.x), b.x1 = std::max(b.x1, p.x), b.y0 = std::min(b.y0, p.y), b.y1 = std::max(b.y1, p.y);
    ++b.n;
  }
  const double R = options.search_range_px;
  for (const auto& [frame, b] : boxes) {
    const double n = static_cast<double>(b.n);
    // The box grown by R on each side: a few points far apart are not dense.
    const double area = (b.x1 - b.x0 + 2 * R) * (b.y1 - b.y0 + 2 * R);
    const double expected = n * 3.14159265358979323846 * R * R / area;
    if (n >= 4 && expected > options.max_mean_candidates)
      throw Error("link.search_range_px: " + format_number(R) + " px gives about " + format_number(expected, 3) +
                  " candidate points per track in frame " + std::to_string(frame) + " (" + std::to_string(b.n) +
                  " points over " + format_number(b.x1 - b.x0, 4) + " x " + format_number(b.y1 - b.y0, 4) +
                  " px), more than link.max_mean_candidates = " + format_number(options.max_mean_candidates) +
                  "; expected a search range below the particle spacing (about " +
                  format_number(std::sqrt(area / n), 3) + " px here)");
  }
}

}  // namespace

double LinkSummary::linked_fraction() const {
  const long long could_link = points - first_frame_points;
  return could_link > 0 ? static_cast<double>(links) / static_cast<double>(could_link) : 0.0;
}

std::string LinkSummary::brief_report() const {
  std::ostringstream s;
  s << "linked " << points << " points over " << frames << " frames into " << tracks
    << " tracks (" << links << " links, " << memory_links << " after a gap); subnets: "
    << subnets << " (" << trivial_subnets << " trivial, " << exact_subnets << " enumerated, "
    << assignment_subnets << " by assignment, largest " << largest_subnet_tracks
    << " tracks); mean candidates " << mean_candidates;
  return s.str();
}

std::vector<long long> link_positions(const std::vector<LinkPoint>& points,
                                      const LinkOptions& options, LinkSummary* summary_out,
                                      const std::vector<long long>& frame_numbers) {
  const auto t_start = std::chrono::steady_clock::now();
  options.validate();
  for (std::size_t i = 0; i < points.size(); ++i)
    if (!std::isfinite(points[i].x) || !std::isfinite(points[i].y))
      throw Error("link: point " + std::to_string(i) + " in frame " + std::to_string(points[i].frame) +
                  ": expected finite x and y");

  // Before any sorting: refused in milliseconds when the range is far above the spacing.
  check_density(points, options);

  // Steps: the sorted distinct frame numbers of the points and of the caller's list (points come
  // in runs of one frame: a run adds its frame once).
  std::vector<long long> frames = frame_numbers;
  for (const LinkPoint& p : points)
    if (frames.empty() || frames.back() != p.frame) frames.push_back(p.frame);
  std::sort(frames.begin(), frames.end());
  frames.erase(std::unique(frames.begin(), frames.end()), frames.end());

  // Points grouped by frame, keeping input order inside a frame (new ids follow it).
  std::vector<std::size_t> order(points.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return points[a].frame < points[b].frame; });

  Linker linker(options);
  std::vector<long long> ids(points.size(), -1);
  std::size_t cursor = 0;
  for (std::size_t step = 0; step < frames.size(); ++step) {
    const long long frame = frames[step];
    const std::size_t begin = cursor;
    while (cursor < order.size() && points[order[cursor]].frame == frame) ++cursor;
    std::vector<double> px, py;
    px.reserve(cursor - begin);
    py.reserve(cursor - begin);
    for (std::size_t i = begin; i < cursor; ++i) {
      px.push_back(points[order[i]].x);
      py.push_back(points[order[i]].y);
    }
    const std::vector<long long> frame_ids =
        linker.link_frame(frame, static_cast<long long>(step), std::move(px), std::move(py));
    for (std::size_t j = 0; j < frame_ids.size(); ++j) ids[order[begin + j]] = frame_ids[j];
    if (options.on_step) options.on_step(step + 1, frames.size());
  }

  LinkSummary summary = linker.finish();
  summary.points = static_cast<long long>(points.size());
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  if (summary_out) *summary_out = summary;
  return ids;
}

}  // namespace biax::tracking
