// The one check helper family (parameter_check.h): every rule gives "<prefix><name> = <value>
// must be <rule>", one message per failed check, none for a value that passes.
#include "diff_drive_can/core/parameter_check.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

using namespace diff_drive_can;

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

TEST(ParameterCheck, ValuesThatPassGiveNoMessage) {
  ParameterCheck c("/ns/");
  c.positive("a", 1e-300);
  c.nonNegative("b", 0.0);
  c.negative("c", -2.0);
  c.atLeast("d", 1e-6, 1e-6);
  c.atMost("e", 24.0, 24.0);
  c.finite("f", -1e300);
  c.notNaN("g", -kInf);
  c.inRange("h", 127, 1, 127);
  c.require("i", "'x'", true, "anything");
  EXPECT_TRUE(c.ok());
  EXPECT_TRUE(c.errors().empty());
}

TEST(ParameterCheck, EachFailedRuleGivesOneMessageInTheOneFormat) {
  ParameterCheck c("/robot1/base_controller/");
  c.positive("control_rate", 0.0);
  c.positive("linear/x/max_velocity", -1.0);
  c.nonNegative("cmd_vel_timeout", -0.5);
  c.negative("min_jerk", 0.0);
  c.atLeast("window", 0.0, 1e-6);
  c.atMost("supply_voltage", 30.0, 24.0, "protocol limit");
  c.inRange("right_node_id", 0, 1, 127);
  c.require("frame", "''", false, "a frame id");
  const std::vector<std::string> expected = {
      "/robot1/base_controller/control_rate = 0 must be > 0",
      "/robot1/base_controller/linear/x/max_velocity = -1 must be > 0",
      "/robot1/base_controller/cmd_vel_timeout = -0.5 must be >= 0",
      "/robot1/base_controller/min_jerk = 0 must be < 0",
      "/robot1/base_controller/window = 0 must be >= 1e-06",
      "/robot1/base_controller/supply_voltage = 30 must be <= 24 (protocol limit)",
      "/robot1/base_controller/right_node_id = 0 must be in 1..127",
      "/robot1/base_controller/frame = '' must be a frame id",
  };
  EXPECT_EQ(c.errors(), expected);
  EXPECT_FALSE(c.ok());
}

TEST(ParameterCheck, NonFiniteValuesAreNamedAsSuchNotAsASignError) {
  // inf > 0 holds, so "inf must be > 0" would be false; the rule that failed is finiteness.
  for (double v : {kNaN, kInf, -kInf}) {
    ParameterCheck c("config/robot.yaml: ");
    c.positive("body/mass", v);
    c.nonNegative("body/linear_friction", v);
    c.atMost("supply_voltage", v, 24.0);
    ASSERT_EQ(c.errors().size(), 3u);
    const std::string value = ParameterCheck::text(v);
    EXPECT_EQ(c.errors()[0], "config/robot.yaml: body/mass = " + value + " must be finite");
    EXPECT_EQ(c.errors()[2], "config/robot.yaml: supply_voltage = " + value + " must be finite");
  }
  ParameterCheck c;
  c.notNaN("max_jerk", kNaN);
  EXPECT_EQ(c.errors(), std::vector<std::string>{"max_jerk = nan must be a number"});
}

TEST(ParameterCheck, AppendKeepsOtherChecksMessagesAndKeyJoinsThePrefix) {
  ParameterCheck inner("/can/");
  inner.inRange("left_node_id", 300, 1, 127);
  ParameterCheck outer("/");
  outer.positive("encoder/counts_per_revolution", -1);
  outer.append(inner.errors());
  ASSERT_EQ(outer.errors().size(), 2u);
  EXPECT_EQ(outer.errors()[1], "/can/left_node_id = 300 must be in 1..127");
  EXPECT_EQ(inner.key("right_node_id"), "/can/right_node_id");
}
