// Identification from bus times, end to end on vcan0 (scripts/with-vcan): identify.launch
// sim:=true with motor_sim simulating a robot other than robot.yaml's
// (test/fixtures/robot_heavy_asymmetric.yaml: heavier, asymmetric right drive train), excite's
// 20 s multi-sine (two periods) through can_driver, bus_recorder logging every frame with its
// kernel stamp; then `identify --candump` with robot.yaml as the prior. A record the guest
// starved (can_driver's commands and the wheel states at a fraction of their rates, stamps
// 90-150 ms late: seen on a loaded host and in a guest's first minute, while hostfs fills its
// cache) is refused by identify, as it must be; the run is then repeated, up to three runs, and
// one record must pass. The record is accepted and M11, M22,
// B11, B22 are each within 5 % of the simulated robot's, M12 and B12 within 5 % of the
// diagonal's scale (√(M11·M22), √(B11·B22)). The same run through the ROS topics (`--bag`) is
// printed beside it, not judged: its stamps are two hand-offs before the bus.
#include <gtest/gtest.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "diff_drive_can/config/robot_parameters_yaml.h"
#include "diff_drive_can/core/model/robot_dynamics.h"
#include "diff_drive_can/core/model/robot_parameters.h"

using namespace diff_drive_can;

namespace {

std::string selfDir() {
  char self[4096] = {0};
  const ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
  const std::string path = n > 0 ? std::string(self, static_cast<std::size_t>(n)) : "";
  return path.substr(0, path.find_last_of('/') + 1);
}

int run(const std::string& command) {
  std::fprintf(stderr, "identify_bus_times_test: %s\n", command.c_str());
  const int rc = std::system(command.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

}  // namespace

TEST(IdentifyFromBusTimes, AHeavierAsymmetricRobotIsIdentifiedWithinFivePercent) {
  const std::string src = PACKAGE_SOURCE_DIR;
  const std::string truth_path = src + "/test/fixtures/robot_heavy_asymmetric.yaml";
  const RobotParameters truth = loadRobotParametersFromYaml(truth_path);
  const Eigen::Matrix2d M = M_V(truth), B = B_V(truth);
  const std::string identify = selfDir() + "identify";
  const std::string model = src + "/config/robot.yaml";
  std::string out;
  int rc = -1;
  for (int attempt = 1; attempt <= 3 && rc != 0; ++attempt) {
    char work_template[] = "/tmp/identify_bus_times_XXXXXX";
    ASSERT_NE(mkdtemp(work_template), nullptr);
    const std::string work = work_template;
    const std::string candump = work + "/ident.candump", bag = work + "/ident.bag";
    ASSERT_EQ(
        run("roslaunch diff_drive_can identify.launch sim:=true can_interface:=vcan0 "
            "i_am_free_to_move:=true duration:=20 truth_model:=" +
            truth_path + " candump:=" + candump + " bag:=" + bag + " > " + work +
            "/launch.log 2>&1; grep -E 'excite:.*(recorded|abort|stop)|bus_recorder:|FATAL' " +
            work + "/launch.log >&2"),
        0);
    run(identify + " --bag " + bag + " --model " + model + " >&2");  // the topics, to compare
    out = work + "/identified.yaml";
    rc =
        run(identify + " --candump " + candump + " --model " + model + " --output " + out + " >&2");
    std::fprintf(stderr, "identify_bus_times_test: attempt %d: identify --candump exit %d\n",
                 attempt, rc);
  }
  ASSERT_EQ(rc, 0) << "the bus record was refused (or failed) three times";
  const YAML::Node y = YAML::LoadFile(out)["identified"];
  Eigen::Matrix2d M_id, B_id;
  for (int k = 0; k < 4; ++k) {
    M_id(k / 2, k % 2) = y["M_V"][k].as<double>();
    B_id(k / 2, k % 2) = y["B_V"][k].as<double>();
  }
  std::fprintf(
      stderr,
      "identify_bus_times_test: true M_V [%.4f %.4f; %.4f], identified [%.4f %.4f; %.4f]\n"
      "identify_bus_times_test: true B_V [%.4f %.4f; %.4f], identified [%.4f %.4f; %.4f]\n",
      M(0, 0), M(0, 1), M(1, 1), M_id(0, 0), M_id(0, 1), M_id(1, 1), B(0, 0), B(0, 1), B(1, 1),
      B_id(0, 0), B_id(0, 1), B_id(1, 1));
  EXPECT_NEAR(M_id(0, 0), M(0, 0), 0.05 * M(0, 0)) << "M11";
  EXPECT_NEAR(M_id(1, 1), M(1, 1), 0.05 * M(1, 1)) << "M22";
  EXPECT_NEAR(B_id(0, 0), B(0, 0), 0.05 * B(0, 0)) << "B11";
  EXPECT_NEAR(B_id(1, 1), B(1, 1), 0.05 * B(1, 1)) << "B22";
  EXPECT_NEAR(M_id(0, 1), M(0, 1), 0.05 * std::sqrt(M(0, 0) * M(1, 1))) << "M12";
  EXPECT_NEAR(B_id(0, 1), B(0, 1), 0.05 * std::sqrt(B(0, 0) * B(1, 1))) << "B12";
}
