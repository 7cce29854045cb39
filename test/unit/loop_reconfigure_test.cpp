// The live parameters (cfg/BaseController.cfg) against the loop's set: every field goes
// through BaseControllerConfig and back, the cfg's defaults are the code's, every key that
// validate() can name has a parameter of that reconfigure name, and the ranges the server
// clamps to accept every value the start-up accepts. The decision on a request
// (LoopReconfigureRequests): the first set, a change, the same values again, a refusal.
#include "diff_drive_can/ros/loop_reconfigure.h"

#include <gtest/gtest.h>

#include <limits>
#include <set>

using namespace diff_drive_can;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Every field set to a value unlike its default, and valid.
BaseControlLoopParameters unusual() {
  BaseControlLoopParameters p;
  p.limits.linear = {true, -0.1, 0.2, true, -0.3, 0.4, true, -0.5, 0.6};
  p.limits.angular = {true, -1.1, 1.2, true, -1.3, 1.4, true, -1.5, 1.6};
  p.limits.preserve_turning_radius = true;
  p.controller = {0.7, 0.8, true};
  p.cmd_vel_timeout = 0.9;
  p.standstill_speed = 0.01;
  return p;
}

std::set<std::string> configNames() {
  std::set<std::string> names;
  for (const auto& d : BaseControllerConfig::__getParamDescriptions__()) names.insert(d->name);
  return names;
}

}  // namespace

TEST(LoopReconfigure, EveryFieldGoesThroughTheConfigAndBack) {
  const BaseControlLoopParameters p = unusual();
  ASSERT_TRUE(p.validate().empty());
  const BaseControllerConfig c = toConfig(p);
  EXPECT_EQ(c.linear_x_min_velocity, -0.1);
  EXPECT_EQ(c.angular_z_max_jerk, 1.6);
  EXPECT_EQ(c.kp, 0.7);
  const BaseControlLoopParameters q = fromConfig(c);
  EXPECT_EQ(describe(q), describe(p));
  for (const SpeedLimiterParameters* a : {&q.limits.linear, &q.limits.angular}) {
    EXPECT_TRUE(a->has_velocity_limits && a->has_acceleration_limits && a->has_jerk_limits);
  }
  EXPECT_EQ(q.limits.angular.min_acceleration, -1.3);
  EXPECT_EQ(q.controller.ki, 0.8);
  EXPECT_TRUE(q.controller.open_loop);
  EXPECT_TRUE(q.limits.preserve_turning_radius);
  EXPECT_EQ(q.cmd_vel_timeout, 0.9);
  EXPECT_EQ(q.standstill_speed, 0.01);
}

TEST(LoopReconfigure, TheCfgDefaultsAreTheCodeDefaults) {
  EXPECT_EQ(describe(fromConfig(BaseControllerConfig::__getDefault__())),
            describe(BaseControlLoopParameters()));
}

TEST(LoopReconfigure, EveryKeyValidateNamesIsAReconfigureParameter) {
  // NaN everywhere: validate() names every double of the set (a NaN is refused even for a
  // disabled limit), and each name must be a parameter of cfg/BaseController.cfg.
  BaseControlLoopParameters p;
  for (SpeedLimiterParameters* a : {&p.limits.linear, &p.limits.angular}) {
    a->min_velocity = a->max_velocity = a->min_acceleration = a->max_acceleration = kNaN;
    a->min_jerk = a->max_jerk = kNaN;
  }
  p.controller.kp = p.controller.ki = kNaN;
  p.cmd_vel_timeout = p.standstill_speed = kNaN;
  const std::vector<std::string> messages = validateReconfigured(p);
  ASSERT_EQ(messages.size(), 2u * 6u + 4u);
  const std::set<std::string> names = configNames();
  for (const std::string& m : messages) {
    const std::string key = m.substr(0, m.find(" = "));
    EXPECT_EQ(names.count(key), 1u) << m;
  }
  EXPECT_EQ(messages.front(), "cmd_vel_timeout = nan must be finite");
  EXPECT_EQ(reconfigureName("linear/x/max_velocity"), "linear_x_max_velocity");
  EXPECT_EQ(reconfigureName("angular/z/has_jerk_limits"), "angular_z_has_jerk_limits");
  EXPECT_EQ(reconfigureName("wheel_speed_controller/kp"), "kp");
  EXPECT_EQ(reconfigureName("standstill_speed"), "standstill_speed");
}

TEST(LoopReconfigure, AnInvalidSetIsNamedByItsReconfigureKeys) {
  // min > max on linear/x while enabled: min_velocity must be <= 0 (the start-up's rule).
  BaseControlLoopParameters p = unusual();
  p.limits.linear.min_velocity = 0.5;
  p.limits.linear.max_velocity = 0.3;
  p.controller.kp = kNaN;
  const std::vector<std::string> m = validateReconfigured(p);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[0], "linear_x_min_velocity = 0.5 must be <= 0 (the axis must be able to stop)");
  EXPECT_EQ(m[1], "kp = nan must be finite");
}

TEST(LoopReconfigure, TheRangesAcceptWhatTheStartUpAccepts) {
  // The server clamps a request to the cfg's [min, max]: a range narrower than validate()
  // would change a valid value. The limits have none (their rules depend on has_*); kp, ki,
  // cmd_vel_timeout and standstill_speed start at 0, validate()'s unconditional bound.
  const BaseControllerConfig lo = BaseControllerConfig::__getMin__();
  const BaseControllerConfig hi = BaseControllerConfig::__getMax__();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(lo.linear_x_min_velocity, -inf);
  EXPECT_EQ(hi.linear_x_min_velocity, inf);
  EXPECT_EQ(lo.angular_z_max_jerk, -inf);
  EXPECT_EQ(lo.kp, 0.0);
  EXPECT_EQ(lo.ki, 0.0);
  EXPECT_EQ(hi.kp, inf);
  EXPECT_EQ(lo.cmd_vel_timeout, 0.0);
  EXPECT_EQ(lo.standstill_speed, 0.0);
  BaseControlLoopParameters p;
  p.controller.kp = p.controller.ki = p.cmd_vel_timeout = 0.0;
  EXPECT_TRUE(p.validate().empty());  // the ranges' lower ends are valid start-up values
}

TEST(LoopReconfigureRequests, FirstSetThenChangesUnchangedAndRefused) {
  ParameterDoubleBuffer<BaseControlLoopParameters> buffer;
  BaseControlLoopParameters loaded = unusual();
  loaded.on_controller_loss = LossReaction::coast;
  LoopReconfigureRequests requests(loaded, buffer);
  std::string text;
  // The server's first callback: the loaded set, handed over as the live set.
  BaseControllerConfig c = toConfig(loaded);
  EXPECT_EQ(requests.handle(c, text), ReconfigureOutcome::first);
  EXPECT_EQ(text, describe(loaded));
  EXPECT_EQ(buffer.published(), 1u);
  // The same values again: nothing to hand over, nothing to say.
  EXPECT_EQ(requests.handle(c, text), ReconfigureOutcome::unchanged);
  EXPECT_TRUE(text.empty());
  EXPECT_EQ(buffer.published(), 1u);
  // A change: published; on_controller_loss (a start-up parameter) stays as loaded.
  c.kp = 1.5;
  EXPECT_EQ(requests.handle(c, text), ReconfigureOutcome::reconfigured);
  EXPECT_EQ(buffer.published(), 2u);
  BaseControlLoopParameters taken;
  ASSERT_TRUE(buffer.take(taken));
  EXPECT_EQ(taken.controller.kp, 1.5);
  EXPECT_EQ(taken.on_controller_loss, LossReaction::coast);
  EXPECT_EQ(requests.inEffect().controller.kp, 1.5);
  // An invalid set: refused whole, the server shows the values in effect again.
  c.kp = 2.5;
  c.linear_x_min_velocity = 0.5;  // must be <= 0
  EXPECT_EQ(requests.handle(c, text), ReconfigureOutcome::refused);
  EXPECT_NE(text.find("linear_x_min_velocity = 0.5 must be"), std::string::npos) << text;
  EXPECT_EQ(c.kp, 1.5);
  EXPECT_EQ(c.linear_x_min_velocity, loaded.limits.linear.min_velocity);
  EXPECT_EQ(buffer.published(), 2u);
}

TEST(LoopReconfigureRequests, ARefusedFirstRequestLeavesTheFirstAcceptedOneFirst) {
  ParameterDoubleBuffer<BaseControlLoopParameters> buffer;
  LoopReconfigureRequests requests(unusual(), buffer);
  std::string text;
  BaseControllerConfig c = toConfig(unusual());
  c.standstill_speed = -1.0;  // must be > 0
  EXPECT_EQ(requests.handle(c, text), ReconfigureOutcome::refused);
  EXPECT_EQ(requests.handle(c, text), ReconfigureOutcome::first);  // c holds the loaded set
  EXPECT_EQ(buffer.published(), 1u);
}
