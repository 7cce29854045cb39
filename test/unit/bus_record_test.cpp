// busRecord: command and feedback frames of a candump log → voltage samples at the bus times
// and encoder samples on the controllers' counter clocks, exact under receive-stamp jitter.
#include "diff_drive_can/bus_record.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace diff_drive_can;

namespace {

constexpr double kTicksPerRad = 2048.0 * 20.0 / (2.0 * M_PI);

CandumpRecord record(double t, const CanFrame& f) {
  CandumpRecord r;
  r.timestamp = t;
  r.interface = "vcan0";
  r.frame = f;
  return r;
}

}  // namespace

TEST(BusRecord, FeedbackIsTimedByTheCounterClockAndVoltagesByTheirStamps) {
  // Both wheels sampled together every 5 ms from t = 1000 s; φ_D = 3t', φ_E = −2t' (t' since the
  // first sample); each frame received 0..10 ms late (exponential, p99 10 ms), in order. A
  // command pair every 10 ms, 1 V then 2 V, the second one with Brake. The encoder samples come
  // out at the sample times (relative to the first frame, offset by the least delay), the
  // angles exact to a tick; the voltages at the command frames' stamps.
  std::mt19937_64 rng(3);
  std::exponential_distribution<double> delay(4.6 / 0.010);
  std::vector<CandumpRecord> frames;
  double last_rx[2] = {0, 0};
  std::vector<std::pair<double, CanFrame>> all;
  for (int k = 0; k < 2000; ++k) {
    const double t_s = 1000.0 + 0.005 * k;
    for (int i = 0; i < 2; ++i) {
      protocol::EncoderFeedback fb;
      const double phi = (i == 0 ? 3.0 : -2.0) * (t_s - 1000.0);
      fb.ticks = static_cast<int32_t>(std::llround(phi * kTicksPerRad));
      fb.counter = static_cast<uint8_t>(k);
      CanFrame f;
      ASSERT_EQ(protocol::encodeFeedback(i == 0 ? 1 : 2, fb, f), protocol::CodecStatus::ok);
      last_rx[i] = std::max(last_rx[i], t_s + delay(rng));
      all.push_back({last_rx[i], f});
    }
    if (k % 2 == 0) {
      for (int i = 0; i < 2; ++i) {
        protocol::VoltageCommand c;
        c.voltage = i == 0 ? 1.0 : 2.0;
        c.enable = true;
        c.brake = i == 1;
        CanFrame f;
        ASSERT_EQ(protocol::encodeCommand(i == 0 ? 1 : 2, c, f), protocol::CodecStatus::ok);
        all.push_back({t_s + 0.001 + 1e-5 * i, f});
      }
    }
  }
  std::stable_sort(all.begin(), all.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  for (const auto& p : all) frames.push_back(record(p.first, p.second));
  BusRecordParameters bp;
  bp.ticks_per_rad = {{kTicksPerRad, kTicksPerRad}};
  const BusRecord r = busRecord(frames, bp);
  EXPECT_EQ(r.stats.feedback_frames, 4000u);
  EXPECT_EQ(r.stats.command_frames, 2000u);
  EXPECT_EQ(r.stats.segments[0], 1u);
  EXPECT_NEAR(r.stats.period[0], 0.005, 2e-7);
  EXPECT_GT(r.stats.delay_p99[0], 0.005);  // the stamps were late; the samples are not
  ASSERT_GT(r.encoders.size(), 1900u);
  for (std::size_t k = 1; k < r.encoders.size(); ++k) {
    EXPECT_NEAR(r.encoders[k].t - r.encoders[k - 1].t, 0.005, 1e-6) << k;
  }
  const EncoderSample& e0 = r.encoders.front();
  for (const EncoderSample& e : r.encoders) {  // the angles move with the sample times
    EXPECT_NEAR(e.phi(0) - e0.phi(0), 3.0 * (e.t - e0.t), 2.0 / kTicksPerRad);
    EXPECT_NEAR(e.phi(1) - e0.phi(1), -2.0 * (e.t - e0.t), 2.0 / kTicksPerRad);
  }
  ASSERT_EQ(r.voltages.size(), 2000u);
  EXPECT_EQ(r.voltages.back().E(0), 1.0);
  EXPECT_EQ(r.voltages.back().E(1), 0.0);  // Brake: the bridge shorts the armature
}
