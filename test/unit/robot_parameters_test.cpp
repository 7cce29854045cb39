// Loading config/robot.yaml and validating RobotParameters (bad values are named, not clamped).
#include "diff_drive_can/core/model/robot_parameters.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "diff_drive_can/config/robot_parameters_yaml.h"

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
  const auto errors = p.validate("/robot1/robot_model/");
  ASSERT_EQ(errors.size(), 3u);
  EXPECT_EQ(errors[0], "/robot1/robot_model/geometry/wheel_separation = 0 must be > 0");
  EXPECT_EQ(errors[1], "/robot1/robot_model/body/mass = nan must be finite");
  EXPECT_EQ(errors[2], "/robot1/robot_model/motors/left/resistance = -1 must be > 0");
}

TEST(RobotParameters, YamlErrorsNameTheFileAndKey) {
  const std::string path = "/tmp/diff_drive_can_bad_robot.yaml";
  std::ofstream(path) << "body:\n  mass: heavy\n";
  try {
    loadRobotParametersFromYaml(path);
    FAIL() << "a non-numeric mass must be refused";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), path + ": body/mass = 'heavy' must be a number");
  }
  EXPECT_THROW(loadRobotParametersFromYaml("/nonexistent/robot.yaml"), std::runtime_error);
}
