// Crocker–Grier linking frame by frame (see link.h for the algorithm and what is fatal).
#include "biax/tracking/link.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <sstream>

#include <spdlog/spdlog.h>

#include "biax/common/error.h"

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
    cell_ = std::max(min_cell, std::sqrt(area / static_cast<double>(n)));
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
    if (items_.empty()) return;
    const int cx = static_cast<int>(std::floor((x - x0_) / cell_));
    const int cy = static_cast<int>(std::floor((y - y0_) / cell_));
    for (int j = std::max(cy - 1, 0); j <= std::min(cy + 1, ny_ - 1); ++j)
      for (int i = std::max(cx - 1, 0); i <= std::min(cx + 1, nx_ - 1); ++i) {
        const int c = cell_index(i, j);
        for (int k = start_[c]; k < start_[c + 1]; ++k) f(items_[k]);
      }
  }
  double cell() const { return cell_; }

 private:
  int cell_x(double x) const { return std::clamp(static_cast<int>((x - x0_) / cell_), 0, nx_ - 1); }
  int cell_y(double y) const { return std::clamp(static_cast<int>((y - y0_) / cell_), 0, ny_ - 1); }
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

// One frame step: candidate bonds from the predictions (tx, ty) to the points (px, py), split
// into subnetworks, each solved for the least total squared displacement. Returns the matched
// point per track (-1: none). Subnet counts go to `stats`, and the number of bonds to
// stats->links (a scratch use of the field).
std::vector<int> solve_step(const std::vector<double>& tx, const std::vector<double>& ty,
                            const std::vector<double>& px, const std::vector<double>& py,
                            const LinkOptions& options, long long frame, LinkSummary* stats) {
  const int n_tracks = static_cast<int>(tx.size()), n_points = static_cast<int>(px.size());
  const double R = options.search_range_px, R2 = R * R;
  std::vector<SubnetBond> bonds;
  if (n_tracks > 0 && n_points > 0) {
    const PointGrid grid(px, py, R);
    for (int k = 0; k < n_tracks; ++k)
      grid.for_each_near(tx[k], ty[k], [&](int j) {
        const double dx = px[j] - tx[k], dy = py[j] - ty[k];
        const double d2 = dx * dx + dy * dy;
        if (d2 <= R2) bonds.push_back({k, j, d2});
      });
    const double mean = static_cast<double>(bonds.size()) / n_tracks;
    if (mean > options.max_mean_candidates && n_tracks >= 4)
      throw Error("link.search_range_px: " + std::to_string(R) + " px gives " + std::to_string(mean) +
                  " candidate points per track in frame " + std::to_string(frame) +
                  " (more than link.max_mean_candidates = " + std::to_string(options.max_mean_candidates) +
                  "); expected a search range below the particle spacing");
  }
  stats->links = static_cast<long long>(bonds.size());
  std::vector<int> match(n_tracks, -1);
  if (bonds.empty()) return match;
  DisjointSets sets(n_tracks + n_points);
  for (const SubnetBond& b : bonds) sets.unite(b.track, n_tracks + b.point);
  std::vector<int> root_of_bond(bonds.size());
  for (std::size_t b = 0; b < bonds.size(); ++b) root_of_bond[b] = sets.find(bonds[b].track);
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

}  // namespace

void LinkOptions::validate(const std::string& source) const {
  if (!std::isfinite(search_range_px) || search_range_px <= 0)
    throw_input_error(source, "link.search_range_px",
                      "a finite distance > 0 px (the largest displacement between frames), got " +
                          std::to_string(search_range_px));
  if (memory < 0)
    throw_input_error(source, "link.memory", "frames >= 0, got " + std::to_string(memory));
  if (!std::isfinite(neighbour_radius_px) || neighbour_radius_px < 0)
    throw_input_error(source, "link.neighbour_radius_px", "px >= 0 (0: 5 x search range)");
  if (max_exact_subnet_tracks < 1)
    throw_input_error(source, "link.max_exact_subnet_tracks", "an integer >= 1");
  if (!(max_mean_candidates > 0)) throw_input_error(source, "link.max_mean_candidates", "a number > 0");
}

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

  // Steps: the sorted distinct frame numbers of the points and of the caller's list.
  std::vector<long long> frames = frame_numbers;
  for (const LinkPoint& p : points) frames.push_back(p.frame);
  std::sort(frames.begin(), frames.end());
  frames.erase(std::unique(frames.begin(), frames.end()), frames.end());

  // Points grouped by frame, keeping input order inside a frame.
  std::vector<std::size_t> order(points.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return points[a].frame < points[b].frame; });

  const double R = options.search_range_px;
  const double neighbour_radius = options.neighbour_radius_px > 0 ? options.neighbour_radius_px : 5 * R;
  LinkSummary summary;
  summary.points = static_cast<long long>(points.size());
  std::vector<long long> ids(points.size(), -1);
  std::vector<Track> tracks;       // every track ever started; index == id
  std::vector<int> live;           // indices of tracks that may still link
  long long candidate_sum = 0, live_sum = 0;
  long long non_empty_frames = 0;

  std::size_t cursor = 0;
  std::vector<double> px, py, tx, ty;  // this frame's points and live tracks' predictions
  for (std::size_t step = 0; step < frames.size(); ++step) {
    const long long frame = frames[step];
    std::size_t begin = cursor;
    while (cursor < order.size() && points[order[cursor]].frame == frame) ++cursor;
    const int n_points = static_cast<int>(cursor - begin);
    ++summary.frames;
    if (n_points > 0 && non_empty_frames++ == 0) summary.first_frame_points = n_points;

    // Drop tracks missing for more than `memory` steps.
    const long long oldest_step = static_cast<long long>(step) - 1 - options.memory;
    live.erase(std::remove_if(live.begin(), live.end(),
                              [&](int t) { return tracks[t].last_step < oldest_step; }),
               live.end());
    const int n_tracks = static_cast<int>(live.size());

    px.resize(n_points);
    py.resize(n_points);
    for (int j = 0; j < n_points; ++j) {
      px[j] = points[order[begin + j]].x;
      py[j] = points[order[begin + j]].y;
    }

    // Velocity of each live track: its own (two positions), else the median of the known
    // velocities of tracks within neighbour_radius, else their median over the frame (drift),
    // else zero. `known` marks the tracks whose velocity counts as known.
    std::vector<double> vx(n_tracks, 0.0), vy(n_tracks, 0.0);
    auto predict = [&](const std::vector<char>& known) {
      std::vector<int> with_v;
      std::vector<double> wx, wy, a, b;
      for (int k = 0; k < n_tracks; ++k)
        if (known[k]) {
          with_v.push_back(k);
          wx.push_back(tracks[live[k]].x);
          wy.push_back(tracks[live[k]].y);
          a.push_back(vx[k]);
          b.push_back(vy[k]);
        }
      const double drift_vx = with_v.empty() ? 0.0 : median(a);
      const double drift_vy = with_v.empty() ? 0.0 : median(b);
      const PointGrid vgrid(wx, wy, neighbour_radius);
      std::vector<double> nvx, nvy;
      for (int k = 0; k < n_tracks; ++k) {
        const Track& tr = tracks[live[k]];
        double ux = vx[k], uy = vy[k];
        if (!tr.has_velocity) {
          ux = drift_vx;
          uy = drift_vy;
          nvx.clear();
          nvy.clear();
          vgrid.for_each_near(tr.x, tr.y, [&](int i) {
            const Track& o = tracks[live[with_v[i]]];
            const double dx = o.x - tr.x, dy = o.y - tr.y;
            if (dx * dx + dy * dy <= neighbour_radius * neighbour_radius) {
              nvx.push_back(vx[with_v[i]]);
              nvy.push_back(vy[with_v[i]]);
            }
          });
          if (!nvx.empty()) {
            ux = median(nvx);
            uy = median(nvy);
          }
        }
        const double dt = static_cast<double>(frame - tr.last_frame);
        tx[k] = tr.x + ux * dt;
        ty[k] = tr.y + uy * dt;
      }
    };

    tx.resize(n_tracks);
    ty.resize(n_tracks);
    std::vector<char> known(n_tracks, 0);
    long long with_own_velocity = 0;
    for (int k = 0; k < n_tracks; ++k) {
      const Track& tr = tracks[live[k]];
      if (options.predict && tr.has_velocity) {
        vx[k] = tr.vx;
        vy[k] = tr.vy;
        known[k] = 1;
        ++with_own_velocity;
      }
    }
    if (options.predict) {
      predict(known);
    } else {
      for (int k = 0; k < n_tracks; ++k) tx[k] = tracks[live[k]].x, ty[k] = tracks[live[k]].y;
    }

    LinkSummary pass_stats;
    std::vector<int> match = solve_step(tx, ty, px, py, options, frame, &pass_stats);

    // Bootstrap (link.h): when most tracks have no velocity of their own (the first step, or a
    // sequence restarting), their neighbours' displacements just found predict them better than
    // zero motion. Re-link with those as long as more tracks link.
    if (options.predict && options.bootstrap && n_tracks > 0 && with_own_velocity * 2 < n_tracks) {
      auto count_links = [](const std::vector<int>& m) {
        return std::count_if(m.begin(), m.end(), [](int j) { return j >= 0; });
      };
      long long best_links = count_links(match);
      // Few links: maybe a common drift larger than the search range. Estimate it as the mode
      // of all track -> point displacements within neighbour_radius (a sharp peak: every track
      // votes for the same vector, while neighbour offsets spread over all directions), then
      // re-link the velocity-less tracks with it.
      if (best_links * 2 < n_tracks - with_own_velocity && n_points > 0) {
        double drift_x = 0, drift_y = 0;
        if (estimate_drift(tracks, live, px, py, neighbour_radius, R, frame, &drift_x, &drift_y)) {
          std::vector<double> sx = tx, sy = ty;
          for (int k = 0; k < n_tracks; ++k) {
            const Track& tr = tracks[live[k]];
            if (tr.has_velocity) continue;
            tx[k] = tr.x + drift_x;
            ty[k] = tr.y + drift_y;
          }
          LinkSummary stats;
          std::vector<int> again = solve_step(tx, ty, px, py, options, frame, &stats);
          if (count_links(again) > best_links) {
            best_links = count_links(again);
            match = std::move(again);
            pass_stats = stats;
            ++summary.bootstrap_passes;
          } else {
            tx = sx;
            ty = sy;
          }
        }
      }
      // Velocities of tracks without one, provisionally from the current matching, then the
      // predictions they give.
      auto predict_from_matching = [&] {
        std::vector<char> provisional = known;
        for (int k = 0; k < n_tracks; ++k) {
          const Track& tr = tracks[live[k]];
          if (tr.has_velocity || match[k] < 0) continue;
          const double dt = static_cast<double>(frame - tr.last_frame);
          vx[k] = (px[match[k]] - tr.x) / dt;
          vy[k] = (py[match[k]] - tr.y) / dt;
          provisional[k] = 1;
        }
        predict(provisional);
      };
      for (int pass = 0; pass < kMaxBootstrapPasses; ++pass) {
        predict_from_matching();
        LinkSummary stats;
        std::vector<int> again = solve_step(tx, ty, px, py, options, frame, &stats);
        const long long links = count_links(again);
        if (links <= best_links) break;
        best_links = links;
        match = std::move(again);
        pass_stats = stats;
        ++summary.bootstrap_passes;
      }
      // Leave the predictions of the accepted pass in tx, ty for the statistics below.
      predict_from_matching();
    }
    summary.subnets += pass_stats.subnets;
    summary.trivial_subnets += pass_stats.trivial_subnets;
    summary.exact_subnets += pass_stats.exact_subnets;
    summary.assignment_subnets += pass_stats.assignment_subnets;
    summary.largest_subnet_tracks = std::max(summary.largest_subnet_tracks, pass_stats.largest_subnet_tracks);
    if (n_tracks > 0 && n_points > 0) {
      candidate_sum += pass_stats.links;  // solve_step stores its bond count here
      live_sum += n_tracks;
    }

    // Apply the links; unmatched points start tracks.
    std::vector<char> point_taken(n_points, 0);
    for (int k = 0; k < n_tracks; ++k) {
      const int j = match[k];
      if (j < 0) continue;
      Track& tr = tracks[live[k]];
      point_taken[j] = 1;
      const double dt = static_cast<double>(frame - tr.last_frame);
      const double dx = px[j] - tx[k], dy = py[j] - ty[k];
      summary.total_squared_displacement_px2 += dx * dx + dy * dy;
      tr.vx = (px[j] - tr.x) / dt;
      tr.vy = (py[j] - tr.y) / dt;
      tr.has_velocity = true;
      if (tr.last_step < static_cast<long long>(step) - 1) ++summary.memory_links;
      tr.x = px[j];
      tr.y = py[j];
      tr.last_frame = frame;
      tr.last_step = static_cast<long long>(step);
      ids[order[begin + j]] = tr.id;
      ++summary.links;
    }
    for (int j = 0; j < n_points; ++j) {
      if (point_taken[j]) continue;
      Track tr;
      tr.id = static_cast<long long>(tracks.size());
      tr.x = px[j];
      tr.y = py[j];
      tr.last_frame = frame;
      tr.last_step = static_cast<long long>(step);
      ids[order[begin + j]] = tr.id;
      tracks.push_back(tr);
      live.push_back(static_cast<int>(tr.id));
    }
  }

  summary.tracks = static_cast<long long>(tracks.size());
  summary.mean_candidates = live_sum > 0 ? static_cast<double>(candidate_sum) / live_sum : 0.0;
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  if (non_empty_frames >= 2 && summary.links == 0)
    throw Error("link.search_range_px: no point linked to the previous frames with a search range of " +
                std::to_string(R) + " px; expected a search range above the frame-to-frame displacement");
  if (summary_out) *summary_out = summary;
  return ids;
}

}  // namespace biax::tracking
