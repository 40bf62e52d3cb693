#pragma once
// The linker's subnetwork solvers (link_subnet.cpp). Internal to biax_tracking: link.cpp solves
// each frame step's subnetworks with them, and the tests and the benchmark include this header
// by its path to check both solvers against brute force and to time them. Not part of link.h,
// because a user links tables, never subnetworks.
#include <vector>

namespace biax::tracking {

// A subnetwork: `tracks` sources, `points` destinations, bonds (track, point, squared distance),
// numbered locally from 0.
struct SubnetBond {
  int track = 0, point = 0;
  double cost = 0;  // squared displacement, px^2
};

// For each track the matched point index or -1 (not linked, cost `unlinked_cost`). Minimises the
// total cost with each point used at most once. Both solvers reach the same optimum (ties aside);
// the enumeration is only the cheaper route for a few tracks, the assignment solver the one that
// stays polynomial for large subnetworks.
std::vector<int> solve_subnet_exact(int tracks, int points, const std::vector<SubnetBond>& bonds,
                                    double unlinked_cost);
std::vector<int> solve_subnet_assignment(int tracks, int points,
                                         const std::vector<SubnetBond>& bonds,
                                         double unlinked_cost);

}  // namespace biax::tracking
