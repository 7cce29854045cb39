// busRecord: command and feedback frames of a candump log → voltage samples at the bus times
// and encoder samples on the controllers' counter clocks, exact under receive-stamp jitter.
#include "diff_drive_can/core/identification/bus_record.h"

#include <gtest/gtest.h>

#include <algorithm>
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

TEST(BusRecord, ACounterPauseIsReindexedAndEachStretchKeepsItsOwnFloor) {
  // One wheel's controller samples every 5 ms; at 2 s its schedule restarts 57.3 ms later (not a
  // whole number of periods) while its counter goes on by one, and later frames come in bursts
  // of 8 (each burst's last frame on time, the others late). The samples keep their true times
  // to 1 µs on both sides of the pause: the counter missed round((57.3 − 5)/5) = 10 periods,
  // re-indexed, and the 2.3 ms left over is in the second stretch's own floor. T̂ from the
  // stamps' lower envelope is not moved by the bursts' extra delay.
  std::vector<CandumpRecord> frames;
  double t_s = 1000.0;
  std::vector<double> truth;
  for (int k = 0; k < 1200; ++k) {
    if (k == 400) t_s += 0.0573 - 0.005;
    truth.push_back(t_s);
    for (int i = 0; i < 2; ++i) {
      protocol::EncoderFeedback fb;
      fb.ticks = static_cast<int32_t>(std::llround(2.0 * (t_s - 1000.0) * kTicksPerRad));
      fb.counter = static_cast<uint8_t>(k);
      CanFrame f;
      ASSERT_EQ(protocol::encodeFeedback(i == 0 ? 1 : 2, fb, f), protocol::CodecStatus::ok);
      const int in_burst = k % 8;  // frames 0..6 of every 8 wait for the 8th
      const double t_r = k > 600 && in_burst != 7 ? t_s + 0.005 * (7 - in_burst) : t_s;
      frames.push_back(record(t_r + 1e-6 * i, f));
    }
    t_s += 0.005;
  }
  std::stable_sort(
      frames.begin(), frames.end(),
      [](const CandumpRecord& a, const CandumpRecord& b) { return a.timestamp < b.timestamp; });
  BusRecordParameters bp;
  bp.ticks_per_rad = {{kTicksPerRad, kTicksPerRad}};
  const BusRecord r = busRecord(frames, bp);
  EXPECT_EQ(r.stats.segments[0], 1u);
  EXPECT_EQ(r.stats.pauses[0], 1u);
  EXPECT_NEAR(r.stats.period[0], 0.005, 1e-8);
  ASSERT_GE(r.encoders.size(), 1190u);  // a right sample without left ones around it is dropped
  // Each encoder sample's time, relative to the first (the first true sample), is a true
  // sample time: the nearest one within 2 µs (the sample before the pause has no left sample
  // within 1.5 periods after it and is dropped).
  for (const EncoderSample& e : r.encoders) {
    const double t = truth.front() + (e.t - r.encoders.front().t);
    const auto near = std::lower_bound(truth.begin(), truth.end(), t - 1e-3);
    ASSERT_NE(near, truth.end());
    EXPECT_NEAR(*near, t, 2e-6) << e.t;
  }
}
