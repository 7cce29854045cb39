// WheelSpeedEstimator on the controller's counter clock: exact under send jitter and bursts
// (FeedbackTransmitter's real send times), the lag it derives, no speed before the period is
// known or after a gap until the window holds samples, and a paused counter re-indexed without
// the pause's displacement ever reading as a speed.
#include "diff_drive_can/core/control/wheel_speed_estimator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "diff_drive_can/core/simulation/feedback_transmitter.h"

using namespace diff_drive_can;

namespace {

constexpr double kTicksPerRad = 2048.0 * 20.0 / (2.0 * M_PI);  ///< robot.yaml: 2048 cpr, 1:20

/// A wheel sampled every period_ns on the controller's clock, its frames leaving through a
/// FeedbackTransmitter and stamped when they leave (1 µs resolution); the counter advances per
/// frame sent. phi(t) is the true wheel angle, quantised to encoder ticks.
struct Wheel {
  explicit Wheel(int64_t period_ns, SendIrregularity send = SendIrregularity())
      : period_ns(period_ns), tx(send) {}
  int64_t period_ns;
  FeedbackTransmitter tx;
  uint8_t counter = 0;
  int64_t next_sample_ns = 0;
  /// Runs to t_end_ns; every frame that leaves goes into `e` (with `baseline` for the first).
  template <typename Phi, typename OnSample>
  void run(WheelSpeedEstimator& e, int64_t t_end_ns, Phi phi, OnSample on_sample) {
    for (int64_t t = next_sample_ns - next_sample_ns % 1000; t <= t_end_ns; t += 1000) {
      if (t >= next_sample_ns) {
        protocol::EncoderFeedback f;
        f.ticks = static_cast<int32_t>(std::floor(phi(1e-9 * next_sample_ns) * kTicksPerRad));
        tx.sample(f, next_sample_ns);
        next_sample_ns += period_ns;
      }
      protocol::EncoderFeedback out;
      while (tx.take(t, out)) {
        e.add(out.ticks / kTicksPerRad, counter++, t, first);
        first = false;
        on_sample(t);
      }
    }
  }
  bool first = true;
};

}  // namespace

TEST(WheelSpeedEstimator, ConstantSpeedIsUnbiasedUnderSendJitterAndBursts) {
  // 7 rad/s, feedback at 50, 100, 200 Hz, send delay p99 10 ms, bursts of 3. The receive stamps'
  // own two-point speed over 20 ms is off by several % here (doc/faults.md); the counter clock
  // is not: the remaining error is T̂'s, σ ≈ 0.1 % of T after the ring fills (bursts correlate
  // the delays: seen up to 0.13 %, so T̂ is checked within 0.3 %), plus the encoder's
  // quantisation (1 tick over a 20 ms window at 7 rad/s: 0.1 %). Mean over 20 s within 0.2 %,
  // every sample within 2 %.
  for (double rate : {50.0, 100.0, 200.0}) {
    for (int burst : {1, 3}) {
      SendIrregularity send;
      send.jitter_p99 = 0.010;
      send.burst_frames = burst;
      send.seed = 7;
      Wheel wheel(std::llround(1e9 / rate), send);
      WheelSpeedEstimator e;
      double sum = 0.0;
      int n = 0;
      wheel.run(
          e, 20000000000LL, [](double t) { return 7.0 * t; },
          [&](int64_t t) {
            if (t < 2000000000LL || !e.valid()) return;
            EXPECT_NEAR(e.speed(), 7.0, 0.14) << rate << " Hz, burst " << burst << ", t " << t;
            sum += e.speed();
            ++n;
          });
      ASSERT_GT(n, 0);
      EXPECT_NEAR(sum / n, 7.0, 0.014) << rate << " Hz, burst " << burst;
      EXPECT_NEAR(e.period(), 1.0 / rate, 3e-3 / rate) << rate << " Hz";
      EXPECT_EQ(e.pauses(), 0u) << "jitter and bursts are not a paused counter";
      EXPECT_EQ(e.restarts(), 1u);
    }
  }
}

TEST(WheelSpeedEstimator, LagIsHalfTheWindowAndTheWindowHoldsMinSamplesAtLowRates) {
  // 100 Hz, window 0.02 s: samples n−2..n, n̄ = n − 1: lag 0.01 s. 50 Hz: 0.02 s is one period,
  // min_samples 3 widens it to n−2..n: lag 1 period = 0.02 s.
  for (double rate : {100.0, 50.0}) {
    Wheel wheel(std::llround(1e9 / rate));
    WheelSpeedEstimator e;
    wheel.run(
        e, 1000000000LL, [](double t) { return 3.0 * t; }, [](int64_t) {});
    ASSERT_TRUE(e.valid());
    EXPECT_NEAR(e.lag(), rate == 100.0 ? 0.01 : 0.02, 1e-6) << rate;
    EXPECT_NEAR(e.speed(), 3.0, 3e-3);
  }
}

TEST(WheelSpeedEstimator, NoSpeedBeforeThePeriodIsKnown) {
  Wheel wheel(5000000);
  WheelSpeedEstimator e;
  int samples = 0;
  wheel.run(
      e, 200000000LL, [](double t) { return 7.0 * t; },
      [&](int64_t) {
        ++samples;
        EXPECT_EQ(e.valid(), samples >= static_cast<int>(WheelSpeedEstimator::kClockSamples))
            << samples;
      });
}

TEST(WheelSpeedEstimator, AGapGivesNoSpeedUntilTheWindowHoldsSamplesAfterIt) {
  // 7 rad/s at 200 Hz; then the transmitter is silent for 0.6 s while the wheel keeps turning
  // (it travels 4.2 rad), its counter paused. The first frame after carries counter + 1: its
  // step is 4.2 rad over "one period". No speed until min_samples samples after the gap, and
  // then the real speed, never 4.2 rad over a short window (840 rad/s).
  Wheel wheel(5000000);
  WheelSpeedEstimator e;
  auto phi = [](double t) { return 7.0 * t; };
  wheel.run(e, 1000000000LL, phi, [](int64_t) {});
  ASSERT_TRUE(e.valid());
  wheel.tx.silence(1000000000LL, 1600000000LL);
  int after = 0;
  wheel.run(e, 2000000000LL, phi, [&](int64_t t) {
    if (t < 1600000000LL) return;
    ++after;
    EXPECT_EQ(e.valid(), after >= 3) << after;
    if (e.valid()) {
      EXPECT_NEAR(e.speed(), 7.0, 0.05) << after;
    }
  });
  EXPECT_EQ(e.restarts(), 2u);
  EXPECT_GT(wheel.tx.droppedSilent(), 100u);
}

TEST(WheelSpeedEstimator, AShortCounterPauseIsReindexedAndNeverReadAsSpeed) {
  // A 50 ms silence (shorter than the 0.1 s gap) with the counter paused: the frames after it
  // are 10 periods later than their counters say. They are pending (late) until kPauseConfirm of
  // them agree, then re-indexed. Meanwhile the speed comes from on-time samples only, and only
  // while the newest of those is less than `gap` older than the newest frame: from ~1.1 s until
  // the pause is confirmed (16 frames after 1.05 s) there is no speed. Whatever speed there
  // is reads 7, never the pause's displacement.
  Wheel wheel(5000000);
  WheelSpeedEstimator e;
  auto phi = [](double t) { return 7.0 * t; };
  wheel.run(e, 1000000000LL, phi, [](int64_t) {});
  wheel.tx.silence(1000000000LL, 1050000000LL);
  int invalid = 0;
  wheel.run(e, 2000000000LL, phi, [&](int64_t t) {
    if (!e.valid()) {
      ++invalid;
      // the last on-time sample is the one at 0.995 s
      EXPECT_GT(t, 1095000000LL) << "no speed only once the on-time samples are a gap old";
      EXPECT_LT(t, 1135000000LL) << "the pause is confirmed after kPauseConfirm frames";
      return;
    }
    EXPECT_NEAR(e.speed(), 7.0, 0.05) << t;
  });
  EXPECT_GT(invalid, 0);
  EXPECT_TRUE(e.valid());
  EXPECT_EQ(e.pauses(), 1u);
  EXPECT_EQ(e.restarts(), 1u);
}

namespace {

/// A wheel at 6 rad/s that brakes at 16 rad/s² (0.8 m/s² on 5 cm wheels) from t = 1 s to
/// −0.3 rad/s, sampled every 5 ms by a controller whose sender stalls: at random times (every
/// 30..300 ms) for 40..160 ms, as motor_sim inside a loaded guest. After a stall the samples due
/// within max_backlog are sent in one burst stamped at its end. The older ones are either
/// dropped and counted (counted_drops: the counter advances, the sample clock keeps its
/// phase) or never taken, the schedule restarting at the end with the counter paused.
struct StallingWheel {
  static double speed(double t) { return t < 1.0 ? 6.0 : std::max(-0.3, 6.0 - 16.0 * (t - 1.0)); }
  /// Runs 4 s; on_sample(t_sampled, e) after each frame the estimator took, with the time
  /// that frame's sample was taken.
  template <typename OnSample>
  static void run(WheelSpeedEstimator& e, uint32_t seed, bool counted_drops, OnSample on_sample) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> length(0.04, 0.16), between(0.03, 0.3);
    const double T = 0.005, dt = 1e-4, max_backlog = 0.05;
    double t = 0.0, phi = 0.0, next_sample = 0.0, next_stall = 0.5;
    uint8_t counter = 0;
    bool first = true;
    auto send = [&](double phi_sampled, double sampled, double stamp) {
      e.add(std::floor(phi_sampled * kTicksPerRad) / kTicksPerRad, counter++,
            std::llround(1e9 * stamp), first);
      first = false;
      on_sample(sampled, e);
    };
    while (t < 4.0) {
      if (t >= next_stall) {
        std::vector<std::pair<double, double>> owed;  // (sample time, angle)
        for (const double end = t + length(rng); t < end; t += dt) {
          if (t >= next_sample) {
            owed.emplace_back(next_sample, phi);
            next_sample += T;
          }
          phi += speed(t) * dt;
        }
        if (counted_drops) {
          while (!owed.empty() && t - owed.front().first > max_backlog) {
            owed.erase(owed.begin());
            ++counter;
          }
        } else if (!owed.empty() && t - owed.front().first > max_backlog) {
          owed.clear();
          next_sample = t;
        }
        for (const auto& o : owed) send(o.second, o.first, t);
        next_stall = t + between(rng);
      }
      if (t >= next_sample) {
        send(phi, t, t);
        next_sample += T;
      }
      phi += speed(t) * dt;
      t += dt;
    }
  }
};

}  // namespace

TEST(WheelSpeedEstimator, StallsWithCountedDropsAndBurstsNeverMisreadTheSpeed) {
  // Every speed given is the wheel's speed at the time it claims (newest sample − lag) within
  // 0.2 rad/s (the window's curvature error at the start of braking); before, T̂ refitted on a
  // burst after a restart read 21.6 rad/s for 6.
  for (uint32_t seed = 1; seed <= 8; ++seed) {
    WheelSpeedEstimator e;
    int valid = 0, samples = 0;
    StallingWheel::run(e, seed, true, [&](double t, const WheelSpeedEstimator& est) {
      ++samples;
      if (!est.valid()) return;
      ++valid;
      EXPECT_NEAR(est.speed(), StallingWheel::speed(t - est.lag()), 0.2)
          << "seed " << seed << ", t " << t;
    });
    EXPECT_EQ(e.pauses(), 0u) << "counted drops are not a pause, seed " << seed;
    EXPECT_NEAR(e.period(), 0.005, 0.005 * 3e-3) << "seed " << seed;
    // Stalls over the 0.1 s gap (about half of them) restart: min_samples and a frame after
    // the burst each, so about 3/4 of the samples give a speed here (stalls 40 % of the time).
    EXPECT_GT(valid, samples * 3 / 4) << "seed " << seed;
  }
}

TEST(WheelSpeedEstimator, RepeatedCounterPausesGiveNoSpeedOnceThePendingSamplesSpanAGap) {
  // The counter pauses at every stall, faster than kPauseConfirm frames confirm each pause:
  // the speed from the last on-time sample would go stale while the wheel brakes (it read
  // +0.08 rad/s for −0.3 over 0.6 s). Once the samples after the last on-time one span more
  // than `gap`, there is no speed. Whatever speed is given was the wheel's speed at most `gap`
  // before the time it claims (a paused counter undercounts the pending samples' time, so
  // until the pause is confirmed the lag is the window's only): within the true speeds of
  // [t − lag − gap, t − lag], ± the window's curvature error.
  const double gap = WheelSpeedEstimatorParameters().gap;
  for (uint32_t seed = 1; seed <= 8; ++seed) {
    WheelSpeedEstimator e;
    int invalid_after_start = 0;
    StallingWheel::run(e, seed, false, [&](double t, const WheelSpeedEstimator& est) {
      if (!est.valid()) {
        if (t > 0.5) ++invalid_after_start;
        return;
      }
      double lo = 1e9, hi = -1e9;
      for (double s = 0.0; s <= gap; s += 1e-3) {
        lo = std::min(lo, StallingWheel::speed(t - est.lag() - s));
        hi = std::max(hi, StallingWheel::speed(t - est.lag() - s));
      }
      EXPECT_GE(est.speed(), lo - 0.2) << "seed " << seed << ", t " << t;
      EXPECT_LE(est.speed(), hi + 0.2) << "seed " << seed << ", t " << t;
    });
    EXPECT_GT(e.pauses(), 0u) << "seed " << seed;
    EXPECT_GT(invalid_after_start, 0) << "seed " << seed;
  }
}

TEST(WheelSpeedEstimator, ABaselineRestartsWithoutAJump) {
  // The counts restart at 1000 rad (a controller reboot): not a 1000 rad step.
  WheelSpeedEstimator e;
  for (int k = 0; k < 40; ++k) e.add(0.01 * k, static_cast<uint8_t>(k), 10000000LL * k, k == 0);
  ASSERT_TRUE(e.valid());
  EXPECT_NEAR(e.speed(), 1.0, 1e-9);
  e.add(1000.0, 0, 400000000LL, true);
  EXPECT_FALSE(e.valid());
  EXPECT_EQ(e.speed(), 0.0);
  e.add(1000.01, 1, 410000000LL, false);
  e.add(1000.02, 2, 420000000LL, false);
  ASSERT_TRUE(e.valid());
  EXPECT_NEAR(e.speed(), 1.0, 1e-9);
}

TEST(WheelSpeedEstimatorParameters, ValidateNamesTheKey) {
  WheelSpeedEstimatorParameters p;
  EXPECT_TRUE(p.validate().empty());
  p.window = 0.0;
  p.min_samples = 1;
  p.gap = -1.0;
  const std::vector<std::string> e = p.validate("~measured_velocity_");
  ASSERT_EQ(e.size(), 3u);
  EXPECT_EQ(e[0], "~measured_velocity_window = 0 must be > 0");
}
