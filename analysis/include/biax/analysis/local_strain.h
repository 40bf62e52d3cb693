#pragma once
// Local strains between two states of a particle assembly, and shear-band membership
// (docs/physics.md, Definitions, "Shear band"): the particle centres of the first state are triangulated (Delaunay); on
// each triangle the displacement is linear, so its gradient is constant and gives the nominal
// (small, engineering) strain of the increment; each particle gets the area-weighted mean over
// its incident triangles; particles whose deviatoric invariant eps_d = eps_s / 2 (docs/physics.md: the
// per-triangle measure is sqrt(((e_xx - e_yy)/2)^2 + e_xy^2) = (eps_1 - eps_3)/2 of the increment)
// is above a threshold (default 0.05) are in the band.
//
// Sign convention as the rest of biax: compression positive. eps_s = eps_1 - eps_3, the difference
// of the principal strains (sqrt((e_xx - e_yy)^2 + 4 e_xy^2), the same in any frame, y up or down);
// eps_v = eps_1 + eps_3. Nominal strain is not rotation-free: a rigid rotation by a gives
// eps_s = 0 but eps_v = 2 (1 - cos a) (0.4 % at 5 degrees).
//
// Triangles that do not describe the local deformation are dropped before averaging:
//  - on the hull of a sample, slivers between nearly collinear centres (a wall's row of
//    particles), whose strain is ill-conditioned;
//  - across holes or a missing particle, triangles much larger than the contact spacing.
// A particle with no triangle left has eps_s = eps_v = NaN and is not in the band.
#include <string>
#include <vector>

#include "biax/common/particle_state.h"

namespace biax::analysis {

struct LocalStrainOptions {
  double band_threshold = 0.05;  // eps_d (= eps_s / 2) above which a particle is in the band (docs/physics.md, Definitions)
  // Drop a triangle whose longest edge exceeds this factor x the median Delaunay edge length.
  double max_edge_factor = 2.5;
  // Drop a triangle of quality below this: q = 4 sqrt(3) A / (a^2 + b^2 + c^2), 1 for an
  // equilateral triangle, 0 for collinear vertices. Contact triangles of a dense packing are
  // above ~0.5; hull slivers along a wall are below ~0.2.
  double min_triangle_quality = 0.25;

  // Throws biax::Error "<source>: <field>: expected ..." naming the first bad field.
  void validate(const std::string& source = "options") const;
};

struct ParticleStrain {
  long long particle = 0;
  double x = 0, y = 0;  // position in the first state (the input's units)
  double eps_s = 0;     // nominal deviatoric strain of the increment, eps_1 - eps_3 (NaN: no triangle)
  double eps_d = 0;     // the band measure of docs/physics.md (Definitions), eps_s / 2 (NaN: no triangle)
  double eps_v = 0;     // nominal volumetric strain, compression positive (NaN: no triangle)
  int triangles = 0;    // incident triangles averaged
  bool in_band = false;
};

struct LocalStrainResult {
  std::vector<ParticleStrain> particles;  // in the input order
  int triangles_used = 0;
  int triangles_dropped = 0;
  double median_edge = 0;           // of the Delaunay edges, in the input's units
  int particles_in_band = 0;
  int particles_without_triangle = 0;
  double band_fraction() const;     // of the particles with a strain
};

// ids[i] names the particle whose centres are before[i] and after[i]. Throws biax::Error when
// fewer than 3 particles, sizes differ, or no triangle survives (all centres on a line).
LocalStrainResult local_strains(const std::vector<long long>& ids, const std::vector<Point2>& before,
                                const std::vector<Point2>& after, const LocalStrainOptions& options);

// The strain of one triangle: displacement gradient from three centres before and after.
struct TriangleStrain {
  double eps_s = 0, eps_v = 0;  // compression positive
  double area = 0;              // before, in the input's units squared (> 0: counter-clockwise)
};
TriangleStrain triangle_strain(const Point2 before[3], const Point2 after[3]);

}  // namespace biax::analysis
