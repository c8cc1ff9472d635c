// [estimator] table of the tire-force estimator (Table 4.1 defaults).
#include <string>
#include <vector>

#include "difflock/estimation/estimator_tuning.hpp"

namespace difflock::estimation {

namespace {

std::vector<double> to_vec(const std::array<double, 4>& a) {
  return {a.begin(), a.end()};
}

std::array<double, 4> to_arr(const std::vector<double>& v) {
  return {v[0], v[1], v[2], v[3]};
}

}  // namespace

EstimatorTuning from_config(const ConfigTable& tbl) {
  EstimatorTuning t;
  // Noise variances in the model's units (rad/s, m/s, N): 1e12 is a standard deviation of
  // 1e6, far beyond any signal of the truck; below 1e-15 a measurement is exact to the
  // last digit of a double, and the filter's gain matrices lose their rank.
  const NumberRule nonneg = NumberRule::closed(0.0, 1e12, "a variance");
  const NumberRule pos = NumberRule::closed(1e-15, 1e12, "a measurement variance");
  t.q_omega = to_arr(tbl.numbers("q_omega", to_vec(t.q_omega), 4, nonneg));
  t.q_speed = tbl.number("q_speed", t.q_speed, nonneg);
  t.q_force = to_arr(tbl.numbers("q_force", to_vec(t.q_force), 4, nonneg));
  t.r_wheel = to_arr(tbl.numbers("r_wheel", to_vec(t.r_wheel), 4, pos));
  t.r_speed = tbl.number("r_speed", t.r_speed, pos);
  // Option (issue 16): the force model; "random_walk" is the thesis.
  const std::string model = tbl.string("force_model", force_model_name(t.force_model),
                                       {force_model_name(ForceModel::random_walk),
                                        force_model_name(ForceModel::integrated_random_walk)});
  t.force_model = model == force_model_name(ForceModel::integrated_random_walk)
                      ? ForceModel::integrated_random_walk
                      : ForceModel::random_walk;
  // N²/s³: the force rate's random-walk intensity. Above 1e16 the rate could change by
  // 10⁷ N/s within one 10 ms tick, a reversal of the largest tire force (µ F_z ≈ 1e5 N) in a
  // tick, i.e. no rate model at all; below 1 the rate would be constant for hours, and the
  // rate states' covariance (and gain) degenerate. Read for both models so a typo fails
  // early; only integrated_random_walk uses it.
  const NumberRule rate = NumberRule::closed(1.0, 1e16, "a force-rate noise intensity, N^2/s^3");
  t.q_force_rate = to_arr(tbl.numbers("q_force_rate", to_vec(t.q_force_rate), 4, rate));
  // Option (issue 16): the brake torques the estimator takes as applied; "request" is the
  // thesis. The actuator itself is the ECU's nominal one (not keys of this table).
  const std::string brakes = tbl.string(
      "brake_input", brake_input_name(t.brake_input),
      {brake_input_name(BrakeInput::request), brake_input_name(BrakeInput::actuator_model)});
  t.brake_input = brakes == brake_input_name(BrakeInput::actuator_model)
                      ? BrakeInput::actuator_model
                      : BrakeInput::request;
  tbl.finish();
  return t;
}

void to_config(const EstimatorTuning& t, toml::table& tbl) {
  auto arr = [](const std::array<double, 4>& a) {
    toml::array out;
    for (double x : a)
      out.push_back(x);
    return out;
  };
  tbl.insert_or_assign("q_omega", arr(t.q_omega));
  tbl.insert_or_assign("q_speed", t.q_speed);
  tbl.insert_or_assign("q_force", arr(t.q_force));
  tbl.insert_or_assign("r_wheel", arr(t.r_wheel));
  tbl.insert_or_assign("r_speed", t.r_speed);
  tbl.insert_or_assign("force_model", force_model_name(t.force_model));
  tbl.insert_or_assign("q_force_rate", arr(t.q_force_rate));
  tbl.insert_or_assign("brake_input", brake_input_name(t.brake_input));
}

std::string brake_input_name(BrakeInput b) {
  return b == BrakeInput::actuator_model ? "actuator_model" : "request";
}

std::string force_model_name(ForceModel m) {
  return m == ForceModel::integrated_random_walk ? "integrated_random_walk" : "random_walk";
}

}  // namespace difflock::estimation
