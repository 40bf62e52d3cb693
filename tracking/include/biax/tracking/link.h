#pragma once
// Linking: Crocker & Grier (1996), "Methods of digital video microscopy for colloidal studies",
// J. Colloid Interface Sci. 179, 298, in the form trackpy implements it.
//
// Frame by frame, every live track (seen in the previous frame, or missing for at most `memory`
// frames) is moved to its PREDICTED position; candidate bonds join a track to each new point
// within `search_range_px` (found with a uniform grid of cell size search_range_px, so O(N)).
// The bonds split into connected subnetworks; each subnetwork is solved for the least total
// squared displacement, where leaving a track unlinked costs search_range_px^2 (trackpy's
// convention) and a point left unlinked starts a new track at no cost:
//   - exactly by recursive enumeration with branch-and-bound pruning when the subnetwork has at
//     most `max_exact_subnet_tracks` tracks (the common case in a packing: 1-3 tracks),
//   - exactly by a sparse shortest-augmenting-path assignment solver (Jonker & Volgenant 1987
//     style: Dijkstra on reduced costs with potentials) for larger ones, so a dense packing or a
//     generous search range never fails with an "oversize subnet" the way trackpy does.
// Both give the same optimum; the enumeration is only the cheaper route for tiny subnets.
//
// Predictor: a track with two or more positions is predicted with its own velocity (last two
// positions, per frame number); a track with one position takes the median velocity of the
// tracks with a velocity within `neighbour_radius_px` of it, else the median over all such
// tracks (the drift). So an affine strain much larger per frame than the search range still
// links once the first step is linked.
// Bootstrap: in a step where most live tracks have no velocity of their own (the first step of
// the sequence), the step is first linked with what is known (zero motion at the start), then
// re-linked with each velocity-less track predicted by the median displacement its neighbours
// just got; repeated (at most 8 passes) while more tracks link. In a smooth deformation field
// this grows the linked region outwards from where displacements are small, so even the first
// step may have displacements several times the search range away from the "still" region, as
// long as neighbours within neighbour_radius_px move alike to within the search range. If the
// first pass links fewer than half of those tracks, a common drift is estimated first (the mode
// of all track-to-point displacements within neighbour_radius_px) and tried as the prediction,
// so a rigid shift of the whole picture up to neighbour_radius_px links too.
//
// Frames and memory: the linker steps through the frame numbers present (in `points`, or the
// caller's list of all frames, which may include frames with no points); numbering may start
// anywhere and have gaps. Memory counts these steps (as trackpy does), so an empty frame that is
// listed counts as a frame a particle was missing from. Velocities are per frame NUMBER, so a
// numbering gap scales the prediction.
//
// Fatal (biax::Error naming the option): search_range_px not finite or <= 0; memory < 0;
// max_exact_subnet_tracks < 1; neighbour_radius_px < 0; a frame where tracks have on average more
// than `max_mean_candidates` candidate points (the search range is several times the
// particle spacing: linking is ambiguous and the subnet solve would be all-against-all); and a
// sequence with two or more non-empty frames in which NO point links (the search range is
// smaller than every displacement). Non-finite point coordinates are an error too.
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace biax::tracking {

struct LinkPoint {
  long long frame = 0;
  double x = 0, y = 0;  // px
};

struct LinkOptions {
  double search_range_px = 10.0;     // largest displacement between a prediction and its match
  int memory = 0;                    // frames a particle may be missing and keep its id
  bool predict = true;               // use the velocity / neighbour predictor (else zero motion)
  bool bootstrap = true;             // re-link a step whose tracks mostly lack a velocity (below)
  double neighbour_radius_px = 0.0;  // neighbours for the fallback predictor; 0: 5 * search range
  int max_exact_subnet_tracks = 8;   // larger subnetworks go to the assignment solver
  // Mean candidate points per track above which it is an error. A packing linked with a search
  // range below the sticker spacing has about 1 (0.87 on the hexagon samples); 10 means a range
  // near twice the spacing, where the matching is a guess and the subnets grow without bound.
  // Checked before any bond is built from each frame's density, then on the bonds themselves.
  double max_mean_candidates = 10.0;
  // Called after each frame step (steps done, steps in all), e.g. for a progress bar.
  std::function<void(std::size_t steps_done, std::size_t steps)> on_step;

  // Throws biax::Error naming the first bad field ("link.search_range_px: expected > 0 ...").
  void validate(const std::string& source = "link options") const;
};

struct LinkSummary {
  long long frames = 0;               // frame steps linked (frames present)
  long long points = 0;
  long long first_frame_points = 0;   // points of the first non-empty frame (cannot link)
  long long tracks = 0;               // distinct particle ids
  long long links = 0;                // points joined to an existing track
  long long memory_links = 0;         // of which after the track was missing >= 1 frame
  long long subnets = 0;              // subnetworks with >= 1 bond
  long long trivial_subnets = 0;      // one track, one candidate
  long long exact_subnets = 0;        // solved by enumeration (2+ bonds)
  long long assignment_subnets = 0;   // solved by the assignment solver
  long long largest_subnet_tracks = 0;
  long long bootstrap_passes = 0;     // accepted re-links of velocity-less steps
  double mean_candidates = 0;         // candidate points per live track, over the sequence
  double total_squared_displacement_px2 = 0;  // of the accepted links (from predictions)
  double seconds = 0;

  double linked_fraction() const;     // links / (points - first_frame_points)
  std::string brief_report() const;
};

// A particle id per input point (ids 0, 1, 2, ... in order of first appearance). `frame_numbers`
// optionally lists every frame of the sequence, including frames without points; if empty, the
// frames are those present in `points`. Points need not be sorted.
std::vector<long long> link_positions(const std::vector<LinkPoint>& points,
                                      const LinkOptions& options, LinkSummary* summary = nullptr,
                                      const std::vector<long long>& frame_numbers = {});

}  // namespace biax::tracking
