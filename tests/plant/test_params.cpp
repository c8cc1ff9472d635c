// TruckParams and the other plant tables: compiled-in defaults equal configs/truck.toml,
// exact round trips, and one clear InputError (file, line, key) for bad input.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "difflock/common/config.hpp"
#include "difflock/plant/dog_clutch.hpp"
#include "difflock/plant/driver.hpp"
#include "difflock/plant/road.hpp"
#include "difflock/plant/sensors.hpp"
#include "difflock/plant/truck_params.hpp"

namespace difflock::plant {
namespace {

const std::string kConfigs = std::string(DIFFLOCK_SOURCE_DIR) + "/configs/";

TruckParams truck_from_text(const std::string& text) {
  const ConfigDocument doc = parse_config_string(text, "test.toml");
  ConfigTable root(doc);
  TruckParams p = truck_from_config(root.table("truck"));
  root.finish();
  return p;
}

InputError expect_input_error(const std::string& text) {
  try {
    truck_from_text(text);
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "no InputError for:\n" << text;
  return InputError("none");
}

TEST(TruckParams, ConfigFileEqualsCompiledInDefaults) {
  const ConfigDocument doc = load_config_file(kConfigs + "truck.toml");
  ConfigTable root(doc);
  const ConfigTable t = root.table("truck");
  // Every compiled-in key must be present in the file (not silently defaulted).
  toml::table defaults;
  to_config(TruckParams{}, defaults);
  for (const auto& [key, value] : defaults) {
    EXPECT_TRUE(t.has(key.str())) << "configs/truck.toml lacks " << key.str();
  }
  EXPECT_EQ(truck_from_config(t), TruckParams{});
  root.finish();
}

TEST(TruckParams, RoundTripsExactly) {
  TruckParams p;
  p.mass_kg = 31234.56789012345;
  p.gear_ratios[3] = 7.123456789012345;
  p.engine_curve_Nm[1] = 2371.0000000000005;
  toml::table t;
  to_config(p, t);
  toml::table root;
  root.insert("truck", t);
  const std::string text = to_toml_string(root);
  EXPECT_EQ(truck_from_text(text), p) << text;
}

TEST(TruckParams, UnknownKeyNamesFileLineKey) {
  const InputError e = expect_input_error("[truck]\nmass_kg = 26000.0\nmas_kg = 1.0\n");
  EXPECT_EQ(e.where().file, "test.toml");
  EXPECT_EQ(e.where().line, 3);
  EXPECT_EQ(e.where().key, "truck.mas_kg");
  EXPECT_NE(std::string(e.what()).find("mass_kg"), std::string::npos) << e.what();  // hint
}

TEST(TruckParams, WrongTypeNamesFileLineKey) {
  const InputError e = expect_input_error("[truck]\n\nwheel_radius_m = \"big\"\n");
  EXPECT_EQ(e.where().line, 3);
  EXPECT_EQ(e.where().key, "truck.wheel_radius_m");
}

TEST(TruckParams, NegativeMassRejected) {
  const InputError e = expect_input_error("[truck]\nmass_kg = -5.0\n");
  EXPECT_EQ(e.where().line, 2);
  EXPECT_EQ(e.where().key, "truck.mass_kg");
}

TEST(TruckParams, UnsortedTorqueCurveRejected) {
  const InputError e = expect_input_error(
      "[truck]\nengine_curve_rpm = [600.0, 500.0]\nengine_curve_Nm = [1.0, 2.0]\n");
  EXPECT_EQ(e.where().key, "truck.engine_curve_rpm");
  EXPECT_EQ(e.where().line, 2);
}

TEST(TruckParams, TorqueCurveInterpolates) {
  const TruckParams p;
  EXPECT_DOUBLE_EQ(p.full_load_torque_Nm(1200.0), 2370.0);
  EXPECT_DOUBLE_EQ(p.full_load_torque_Nm(1700.0), 0.5 * (2370.0 + 1800.0));
  EXPECT_DOUBLE_EQ(p.full_load_torque_Nm(1900.0), 1800.0);
  EXPECT_DOUBLE_EQ(p.full_load_torque_Nm(3000.0), 0.0);
  EXPECT_THROW(p.gear_ratio(13), InputError);
  EXPECT_DOUBLE_EQ(p.gear_ratio(9), 2.08);
}

TEST(OtherTables, RoundTrip) {
  RoadParams r;
  r.type = "gravel";
  r.gravel_seed_left = 12345;
  r.gravel_std = 0.1234567890123;
  ClutchParams c{0.3, 1.25, 0.15};
  SensorParams s{0.07, 0.01, 99};
  DriverParams d{1234.5, 67.25};
  toml::table root, tr, tc, ts, td;
  to_config(r, tr);
  to_config(c, tc);
  to_config(s, ts);
  to_config(d, td);
  root.insert("road", tr);
  root.insert("clutch", tc);
  root.insert("sensors", ts);
  root.insert("driver", td);
  const ConfigDocument doc = parse_config_string(to_toml_string(root), "rt.toml");
  ConfigTable t(doc);
  EXPECT_EQ(road_from_config(t.table("road")), r);
  const ClutchParams c2 = clutch_from_config(t.table("clutch"));
  EXPECT_EQ(c2.omega_lb_radps, c.omega_lb_radps);
  EXPECT_EQ(c2.omega_ub_radps, c.omega_ub_radps);
  EXPECT_EQ(c2.t_engage_s, c.t_engage_s);
  const SensorParams s2 = sensors_from_config(t.table("sensors"));
  EXPECT_EQ(s2.wheel_speed_noise_radps, s.wheel_speed_noise_radps);
  EXPECT_EQ(s2.seed, s.seed);
  const DriverParams d2 = driver_from_config(t.table("driver"));
  EXPECT_EQ(d2.kp_Nm_per_mps, d.kp_Nm_per_mps);
  EXPECT_EQ(d2.ki_Nm_per_m, d.ki_Nm_per_m);
  t.finish();
}

TEST(OtherTables, BuiltInRoadFilesLoad) {
  for (const char* f : {"roads/split_mu.toml", "roads/gravel.toml"}) {
    const ConfigDocument doc = load_config_file(kConfigs + f);
    ConfigTable root(doc);
    const RoadParams p = road_from_config(root.table("road"));
    root.finish();
    EXPECT_NO_THROW(Road{p}) << f;
  }
}

TEST(OtherTables, ClutchWindowMustBeOrdered) {
  const ConfigDocument doc =
      parse_config_string("[clutch]\nomega_lb_radps = 2.0\nomega_ub_radps = 1.0\n", "c.toml");
  ConfigTable root(doc);
  try {
    clutch_from_config(root.table("clutch"));
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.where().key, "clutch.omega_ub_radps");
    EXPECT_EQ(e.where().line, 3);
  }
}

// Friction-map CSV errors name the file, the line and the column.
class FrictionCsv : public ::testing::Test {
 protected:
  std::filesystem::path write(const std::string& text) {
    const auto path = std::filesystem::temp_directory_path() /
                      ("difflock_plant_map_" + std::to_string(counter_++) + ".csv");
    std::ofstream(path) << text;
    files_.push_back(path);
    return path;
  }
  void TearDown() override {
    for (const auto& f : files_)
      std::filesystem::remove(f);
  }
  InputError error_of(const std::string& text) {
    const auto path = write(text);
    FrictionMap l, r;
    try {
      load_friction_csv(path, l, r);
    } catch (const InputError& e) {
      EXPECT_EQ(e.where().file, path.string());
      return e;
    }
    ADD_FAILURE() << "no error for " << text;
    return InputError("none");
  }
  std::vector<std::filesystem::path> files_;
  int counter_ = 0;
};

TEST_F(FrictionCsv, ReadsAndInterpolates) {
  const auto path = write("distance_m,mu_left,mu_right\n0,0.1,0.8\n10,0.3,0.6\n");
  FrictionMap l, r;
  load_friction_csv(path, l, r);
  EXPECT_DOUBLE_EQ(l.mu_at(5.0), 0.2);
  EXPECT_DOUBLE_EQ(r.mu_at(5.0), 0.7);
  EXPECT_DOUBLE_EQ(l.mu_at(-1.0), 0.1);
  EXPECT_DOUBLE_EQ(r.mu_at(99.0), 0.6);
}

TEST_F(FrictionCsv, NonIncreasingDistance) {
  const InputError e = error_of("distance_m,mu_left,mu_right\n0,0.1,0.8\n5,0.1,0.8\n5,0.2,0.2\n");
  EXPECT_EQ(e.where().line, 4);
  EXPECT_EQ(e.where().key, "distance_m");
}

TEST_F(FrictionCsv, NaNRejected) {
  const InputError e = error_of("distance_m,mu_left,mu_right\n0,0.1,0.8\n1,nan,0.8\n");
  EXPECT_EQ(e.where().line, 3);
  EXPECT_EQ(e.where().key, "mu_left");
}

TEST_F(FrictionCsv, NegativeMuAndBadHeader) {
  EXPECT_EQ(error_of("distance_m,mu_left,mu_right\n0,0.1,-0.8\n").where().key, "mu_right");
  EXPECT_EQ(error_of("d,l,r\n0,0.1,0.8\n").where().line, 1);
  EXPECT_EQ(error_of("distance_m,mu_left,mu_right\n0,abc,0.8\n").where().key, "mu_left");
}

}  // namespace
}  // namespace difflock::plant
