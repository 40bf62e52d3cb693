#include "biax/common/config.h"

#include <gtest/gtest.h>

#include "biax/common/error.h"

namespace {

struct Options {
  double sigma3 = 39.2e3;
  int corners = 6;
  bool periodic = false;
  std::string shape = "polygon";
  std::vector<double> snapshots{0.0, 0.15};
};

void bind(biax::ConfigSchema& schema, Options& o) {
  schema.add("loading.sigma3", &o.sigma3, "Pa", "confining pressure").positive();
  schema.add("particles.corners", &o.corners, "-", "corners per polygon").range(3, 1000);
  schema.add("boundary.periodic", &o.periodic, "-", "periodic cell");
  schema.add("particles.shape", &o.shape, "-", "shape").choices({"disk", "polygon"});
  schema.add("output.snapshots", &o.snapshots, "-", "strains").non_negative();
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const biax::Error& e) {
    return e.what();
  }
  return "";
}

TEST(ConfigSchema, LoadsTomlAndOverrides) {
  Options o;
  biax::ConfigSchema schema;
  bind(schema, o);
  schema.load_text("[loading]\nsigma3 = 19600\n[particles]\ncorners = 5\nshape = \"disk\"\n", "a.toml");
  EXPECT_DOUBLE_EQ(o.sigma3, 19600.0);  // an integer literal is accepted for a number
  EXPECT_EQ(o.corners, 5);
  EXPECT_EQ(o.shape, "disk");
  schema.apply_override("loading.sigma3=58.8e3");
  schema.apply_override("output.snapshots=[0.1, 0.3]");
  schema.apply_override("particles.shape=polygon");  // bare string
  EXPECT_DOUBLE_EQ(o.sigma3, 58.8e3);
  EXPECT_EQ(o.snapshots, (std::vector<double>{0.1, 0.3}));
  EXPECT_EQ(o.shape, "polygon");
  EXPECT_EQ(schema.to_json()["loading"]["sigma3"].get<double>(), 58.8e3);
}

TEST(ConfigSchema, ErrorsNameFileAndKey) {
  Options o;
  biax::ConfigSchema schema;
  bind(schema, o);
  EXPECT_NE(error_of([&] { schema.load_text("[loading]\nsigma = 1\n", "b.toml"); }).find("b.toml: key 'loading.sigma': unknown"), std::string::npos);
  EXPECT_NE(error_of([&] { schema.load_text("[loading]\nsigma3 = \"x\"\n", "c.toml"); }).find("c.toml: key 'loading.sigma3': expected a number"), std::string::npos);
  EXPECT_NE(error_of([&] { schema.apply_override("loading.sigma3=-5"); }).find("key 'loading.sigma3': expected a value > 0"), std::string::npos);
  EXPECT_NE(error_of([&] { schema.apply_override("particles.corners=2"); }).find("particles.corners"), std::string::npos);
  EXPECT_NE(error_of([&] { schema.apply_override("particles.shape=cube"); }).find("expected one of disk, polygon"), std::string::npos);
  EXPECT_NE(error_of([&] { schema.load_text("[loading\n", "d.toml"); }).find("d.toml:1: invalid TOML"), std::string::npos);
}

TEST(ConfigSchema, DescribeListsDefaultsAndRoundTrips) {
  Options o;
  biax::ConfigSchema schema;
  bind(schema, o);
  const std::string text = schema.describe();
  EXPECT_NE(text.find("sigma3 = 39200.0  # [Pa] confining pressure"), std::string::npos);
  o.corners = 11;
  const std::string dumped = schema.to_toml();
  Options p;
  biax::ConfigSchema other;
  bind(other, p);
  other.load_text(dumped, "dump");
  EXPECT_EQ(p.corners, 11);
  EXPECT_EQ(p.snapshots, o.snapshots);
}

}  // namespace
