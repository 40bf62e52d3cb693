#include "protocol_state.h"

#include "biax/common/error.h"
#include "biax/dem/walls.h"

namespace biax::biaxial::detail {

NLOHMANN_JSON_SERIALIZE_ENUM(Phase, {{Phase::Start, "start"}, {Phase::Shear, "shear"}, {Phase::Done, "done"}})

namespace {

// A history row as a JSON array: step, then history.csv's numeric columns in their order.
nlohmann::json row_to_json(const HistoryRow& r) {
  nlohmann::json a = nlohmann::json::array({r.step});
  for (const auto& c : history_numeric_columns()) a.push_back(r.*(c.member));
  return a;
}

HistoryRow row_from_json(const nlohmann::json& a) {
  const auto& columns = history_numeric_columns();
  if (!a.is_array() || a.size() != columns.size() + 1)
    throw Error("expected " + std::to_string(columns.size() + 1) + " values per history row");
  HistoryRow r;
  r.step = a[0].get<long long>();
  for (std::size_t k = 0; k < columns.size(); ++k) r.*(columns[k].member) = a[k + 1].get<double>();
  return r;
}

// Every field once, with its key. `visit(key, field)` is called for each, on a const state when
// writing and a mutable one when reading.
template <class State, class Visit>
void visit_fields(State& s, Visit&& visit) {
  visit("phase", s.phase);
  visit("sample.small", s.sample.small);
  visit("sample.big", s.sample.big);
  visit("sample.box_width", s.sample.box_width);
  visit("sample.box_height", s.sample.box_height);
  visit("sample.initial_scale", s.sample.initial_scale);
  visit("sample.expansion_steps", s.sample.expansion_steps);
  visit("sample.void_ratio_generated", s.sample.void_ratio_generated);
  visit("h0", s.h0);
  visit("w0", s.w0);
  visit("rate", s.rate);
  visit("mean_diameter", s.mean_diameter);
  visit("servo_speed", s.servo_speed);
  visit("next_history", s.next_history);
  visit("next_snapshot", s.next_snapshot);
  visit("next_frame", s.next_frame);
  visit("frame_index", s.frame_index);
  visit("shear_start_step", s.shear_start_step);
  visit("shear_start_time", s.shear_start_time);
  visit("right_servo_integral", s.right_servo.accumulated);
  visit("average.sigma_1", s.average.sum.sigma_1);
  visit("average.sigma_3", s.average.sum.sigma_3);
  visit("average.sigma_3_held", s.average.sum.sigma_3_held);
  visit("average.normal_force", s.average.sum.normal_force);
  visit("average.tangential_force", s.average.sum.tangential_force);
  visit("average.damping_x", s.average.sum.damping_x);
  visit("average.damping_y", s.average.sum.damping_y);
  visit("average.samples", s.average.samples);
  visit("lateral_rate", s.lateral_rate);
  visit("void_ratio_achieved", s.void_ratio_achieved);
  visit("isotropic_converged", s.isotropic_converged);
  visit("steps_generation", s.steps_generation);
  visit("steps_isotropic", s.steps_isotropic);
  visit("seconds_before", s.seconds_before);
  visit("max_inertial", s.max_inertial);
  visit("max_sigma3_deviation", s.max_sigma3_deviation);
  visit("frame_loads", s.frame_loads);
  visit("warnings", s.warnings);
}

}  // namespace

BoundarySample boundary_sample(const dem::World& world, const BiaxialConfig& config, dem::Vec2 damping) {
  const LoadingStresses loads = shear_stresses(world, config);
  BoundarySample s;
  s.sigma_1 = loads.sigma_1;
  s.sigma_3 = loads.sigma_3;
  s.sigma_3_held = held_lateral_stress(world, config);
  for (int k : {dem::kBottom, dem::kRight, dem::kTop, dem::kLeft}) {
    if (world.walls.empty()) break;  // a periodic cell: no walls, zero forces
    const dem::Wall& wall = world.walls[static_cast<std::size_t>(k)];
    const bool horizontal = k == dem::kBottom || k == dem::kTop;
    s.normal_force[static_cast<std::size_t>(k)] = wall.normal_force;
    s.tangential_force[static_cast<std::size_t>(k)] = horizontal ? wall.force.x : wall.force.y;
  }
  s.damping_x = damping.x;
  s.damping_y = damping.y;
  return s;
}

void BoundaryAverage::add(const BoundarySample& s) {
  sum.sigma_1 += s.sigma_1;
  sum.sigma_3 += s.sigma_3;
  sum.sigma_3_held += s.sigma_3_held;
  for (std::size_t k = 0; k < 4; ++k) {
    sum.normal_force[k] += s.normal_force[k];
    sum.tangential_force[k] += s.tangential_force[k];
  }
  sum.damping_x += s.damping_x;
  sum.damping_y += s.damping_y;
  ++samples;
}

BoundarySample BoundaryAverage::mean() const {
  const double n = static_cast<double>(samples);
  BoundarySample m;
  m.sigma_1 = sum.sigma_1 / n;
  m.sigma_3 = sum.sigma_3 / n;
  m.sigma_3_held = sum.sigma_3_held / n;
  for (std::size_t k = 0; k < 4; ++k) {
    m.normal_force[k] = sum.normal_force[k] / n;
    m.tangential_force[k] = sum.tangential_force[k] / n;
  }
  m.damping_x = sum.damping_x / n;
  m.damping_y = sum.damping_y / n;
  return m;
}

nlohmann::json to_json(const ProtocolState& s) {
  nlohmann::json j = {{"format", kCheckpointFormat}};
  visit_fields(s, [&](const char* key, const auto& field) { j[key] = field; });
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& r : s.history) rows.push_back(row_to_json(r));
  j["history"] = std::move(rows);
  return j;
}

ProtocolState protocol_state_from_json(const nlohmann::json& j, const std::string& source) {
  if (j.value("format", std::string()) != kCheckpointFormat)
    throw Error(source + ": key 'format': expected " + kCheckpointFormat + " (a checkpoint of another biax version)");
  ProtocolState s;
  const char* current = "history";
  try {
    visit_fields(s, [&](const char* key, auto& field) {
      current = key;
      j.at(key).get_to(field);
    });
    current = "history";
    for (const auto& a : j.at("history")) s.history.push_back(row_from_json(a));
  } catch (const nlohmann::json::exception& e) {
    throw Error(source + ": key '" + current + "': " + e.what());
  } catch (const Error& e) {
    throw Error(source + ": key '" + current + "': " + e.what());
  }
  return s;
}

}  // namespace biax::biaxial::detail
