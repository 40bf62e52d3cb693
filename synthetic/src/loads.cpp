#include "biax/synthetic/loads.h"

namespace biax::synthetic {

std::vector<LoadRow> synthetic_loads(const ScenarioOptions& o, const LoadModel& m) {
  std::vector<LoadRow> rows;
  for (int k = 0; k < o.frames; ++k) {
    const AffineStrain e = scenario_strain(o, k);
    LoadRow r;
    r.frame = o.first_frame + k;
    r.eps_1 = e.eps_1, r.eps_3 = e.eps_3;
    r.eps_v = e.eps_1 + e.eps_3;
    r.eps_s = e.eps_1 - e.eps_3;
    r.top_displacement_m = e.eps_1 * o.box_height_m;
    r.side_displacement_m = -e.eps_3 * o.box_width_m;
    r.sigma_3_pa = m.sigma_3_pa;
    const double q = m.q_max_over_sigma3 * m.sigma_3_pa * r.eps_s / (r.eps_s + m.hardening_strain);
    r.sigma_1_pa = m.sigma_3_pa + q;
    const double width = o.box_width_m * (1 - e.eps_3), height = o.box_height_m * (1 - e.eps_1);
    r.top_force_n = r.sigma_1_pa * width * m.rod_length_m;
    r.side_force_n = r.sigma_3_pa * height * m.rod_length_m;
    rows.push_back(r);
  }
  return rows;
}

}  // namespace biax::synthetic
