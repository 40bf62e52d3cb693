// The two subnetwork solvers of the linker (see link.h): exact enumeration for tiny subnets and
// a sparse shortest-augmenting-path assignment solver for any size. Both minimise
//   sum over linked tracks of (squared displacement) + (unlinked tracks) * unlinked_cost
// with every point used at most once; points left over start new tracks at no cost.
#include <algorithm>
#include <cstddef>
#include <limits>
#include <queue>
#include <utility>
#include <vector>

#include "link_internal.h"

namespace biax::tracking {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Option {
  int point;  // -1: not linked
  double cost;
};

// Depth-first enumeration with branch and bound (the recursive search of trackpy's
// subnet linker, plus a lower bound): track t picks one of its options in increasing cost;
// the bound is the cost so far plus every remaining track's cheapest option.
struct Enumerator {
  std::vector<std::vector<Option>> options;  // per track, ascending cost
  std::vector<double> tail_bound;            // sum of cheapest options of tracks t..end
  std::vector<char> used;
  std::vector<int> current, best;
  double best_cost = kInf;

  void search(std::size_t t, double cost) {
    if (cost + tail_bound[t] >= best_cost) return;
    if (t == options.size()) {
      best_cost = cost;
      best = current;
      return;
    }
    for (const Option& o : options[t]) {
      if (cost + o.cost + tail_bound[t + 1] >= best_cost) break;  // options ascend: none better
      if (o.point >= 0) {
        if (used[o.point]) continue;
        used[o.point] = 1;
      }
      current[t] = o.point;
      search(t + 1, cost + o.cost);
      if (o.point >= 0) used[o.point] = 0;
    }
  }
};

}  // namespace

std::vector<int> solve_subnet_exact(int tracks, int points, const std::vector<SubnetBond>& bonds,
                                    double unlinked_cost) {
  Enumerator e;
  e.options.assign(tracks, {});
  for (const SubnetBond& b : bonds) e.options[b.track].push_back({b.point, b.cost});
  for (auto& o : e.options) {
    o.push_back({-1, unlinked_cost});
    std::stable_sort(o.begin(), o.end(), [](const Option& a, const Option& b) { return a.cost < b.cost; });
  }
  // Tracks with fewer options first: a narrower tree near the root prunes more.
  std::vector<int> order(tracks);
  for (int t = 0; t < tracks; ++t) order[t] = t;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return e.options[a].size() < e.options[b].size();
  });
  std::vector<std::vector<Option>> sorted(tracks);
  for (int k = 0; k < tracks; ++k) sorted[k] = e.options[order[k]];
  e.options = std::move(sorted);
  e.tail_bound.assign(tracks + 1, 0.0);
  for (int k = tracks - 1; k >= 0; --k) e.tail_bound[k] = e.tail_bound[k + 1] + e.options[k].front().cost;
  e.used.assign(points, 0);
  e.current.assign(tracks, -1);
  e.best.assign(tracks, -1);  // all unlinked is always feasible
  e.best_cost = tracks * unlinked_cost * (1.0 + 1e-12) + 1e-300;
  e.search(0, 0.0);
  std::vector<int> result(tracks, -1);
  for (int k = 0; k < tracks; ++k) result[order[k]] = e.best[k];
  return result;
}

std::vector<int> solve_subnet_assignment(int tracks, int points,
                                         const std::vector<SubnetBond>& bonds,
                                         double unlinked_cost) {
  // Rows: tracks. Columns: the points, then one private "not linked" column per track
  // (column points + t, cost unlinked_cost), so every row always has a feasible column and the
  // problem is a rectangular assignment rows <= columns. Successive shortest augmenting paths
  // with Dijkstra on reduced costs c - u(row) - v(col) >= 0 (tight on matched edges); each
  // search stops at the first free column popped, so in a packing it stays local.
  const int columns = points + tracks;
  std::vector<std::vector<std::pair<int, double>>> adjacency(tracks);
  for (const SubnetBond& b : bonds) adjacency[b.track].push_back({b.point, b.cost});
  for (int t = 0; t < tracks; ++t) adjacency[t].push_back({points + t, unlinked_cost});

  std::vector<double> u(tracks, 0.0), v(columns, 0.0);
  std::vector<int> row_of_column(columns, -1), column_of_row(tracks, -1);
  std::vector<double> dist(columns, kInf), row_dist(tracks, 0.0);
  std::vector<int> predecessor(columns, -1);
  std::vector<char> finalized(columns, 0);
  std::vector<int> touched_columns, scanned_rows, finalized_columns;
  using Entry = std::pair<double, int>;

  for (int root = 0; root < tracks; ++root) {
    std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> heap;
    touched_columns.clear();
    scanned_rows.clear();
    finalized_columns.clear();
    auto scan_row = [&](int row, double d) {
      row_dist[row] = d;
      scanned_rows.push_back(row);
      for (const auto& [col, cost] : adjacency[row]) {
        if (finalized[col]) continue;
        const double nd = d + cost - u[row] - v[col];
        if (nd < dist[col]) {
          if (dist[col] == kInf) touched_columns.push_back(col);
          dist[col] = nd;
          predecessor[col] = row;
          heap.push({nd, col});
        }
      }
    };
    scan_row(root, 0.0);
    int sink = -1;
    double delta = 0;
    while (!heap.empty()) {
      const auto [d, col] = heap.top();
      heap.pop();
      if (finalized[col] || d > dist[col]) continue;
      if (row_of_column[col] < 0) {
        sink = col;
        delta = d;
        break;
      }
      finalized[col] = 1;
      finalized_columns.push_back(col);
      scan_row(row_of_column[col], d);
    }
    // sink always exists: the root's private column is free until the root is matched.
    for (int row : scanned_rows) u[row] += delta - row_dist[row];
    for (int col : finalized_columns) v[col] += dist[col] - delta;
    // Augment along the predecessor chain.
    for (int col = sink; col >= 0;) {
      const int row = predecessor[col];
      const int previous_col = column_of_row[row];
      column_of_row[row] = col;
      row_of_column[col] = row;
      col = row == root ? -1 : previous_col;
    }
    for (int col : touched_columns) {
      dist[col] = kInf;
      finalized[col] = 0;
    }
  }
  std::vector<int> result(tracks, -1);
  for (int t = 0; t < tracks; ++t) result[t] = column_of_row[t] < points ? column_of_row[t] : -1;
  return result;
}

}  // namespace biax::tracking
