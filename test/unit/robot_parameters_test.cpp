// Loading config/robot.yaml and validating RobotParameters (bad values are named, not clamped).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "diff_drive_can/robot_parameters.h"

using namespace diff_drive_can;

TEST(RobotParameters, PackageConfigLoadsAndIsValid) {
  std::vector<std::string> used;
  const RobotParameters p =
      loadRobotParametersFromYaml(std::string(PACKAGE_SOURCE_DIR) + "/config/robot.yaml", &used);
  EXPECT_TRUE(p.validate().empty());
  EXPECT_DOUBLE_EQ(p.geometry.b, 0.30);
  EXPECT_DOUBLE_EQ(p.motor_left.gear_ratio, 20.0);
  EXPECT_EQ(used.size(), 18u);
  for (const std::string& line : used) EXPECT_EQ(line.find("(default)"), std::string::npos) << line;
}

TEST(RobotParameters, InvalidValuesAreNamed) {
  RobotParameters p;
  p.geometry.b = 0.0;
  p.motor_left.resistance = -1.0;
  p.mass = std::nan("");
  p.linear_friction = 0.0;  // zero friction is physical
  const auto errors = p.validate();
  ASSERT_EQ(errors.size(), 3u);
  EXPECT_NE(errors[0].find("geometry/wheel_separation"), std::string::npos);
  EXPECT_NE(errors[1].find("body/mass"), std::string::npos);
  EXPECT_NE(errors[2].find("motors/left/resistance"), std::string::npos);
}

TEST(RobotParameters, YamlErrorsNameTheFileAndKey) {
  const std::string path = "/tmp/diff_drive_can_bad_robot.yaml";
  std::ofstream(path) << "body:\n  mass: heavy\n";
  try {
    loadRobotParametersFromYaml(path);
    FAIL() << "a non-numeric mass must be refused";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("body/mass"), std::string::npos) << e.what();
  }
  EXPECT_THROW(loadRobotParametersFromYaml("/nonexistent/robot.yaml"), std::runtime_error);
}
