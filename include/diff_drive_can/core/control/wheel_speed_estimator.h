// One wheel's measured speed W_meas,i for the control loop, from its encoder samples timed by
// the controller's own sample clock instead of their receive stamps.
//
// Why not the receive stamps: a feedback frame sampled at t_s is stamped t_r = t_s + d, d ≥ 0
// the controller's send delay plus the adapter's and the kernel's (jitter, and whole bursts
// delivered at one instant). A speed Δφ/Δt_r over a short window is then biased high by
// ≈ Var(Δd)/Δt² (E[1/x] > 1/E[x]), and a burst's equal stamps make it a ratio of noise
// (doc/faults.md, "Irregular feedback", measures it). The feedback's rolling counter is the
// controller's own clock: +1 per frame at its fixed rate, so frame k was sampled at
//   t_s,k = a + T·n_k,   n_k the unwrapped counter (lost frames advance it by their gap),
// with T the controller's period and a the minimum delay. Both come from the stamps:
//   T̂: least-squares slope of t_r on n over the last kCapacity samples (exact n, noise in t_r
//      only: unbiased; σ_T = σ_d/√(Σ(n − n̄)²), 2.2 ms p99-10 ms jitter over 128 samples:
//      5·10⁻⁶ s, 0.1 % of a 5 ms period);
//   floor: min over those samples of o_k = t_r,k − T̂·n_k, the on-time frames' offset a.
// A frame with o_k ≤ floor + max(T̂/2, kLateFactor·mean(o − floor)) is on time (the mean delay
// above the floor of the older samples: for exponential delays 5× the mean is their 99.3rd
// percentile). Frames after the last on-time one are pending:
// late (jitter, a burst being built) or sampled later than their counter says (a controller
// whose transmitter was blocked does not advance its counter: a pause). The speed uses the
// samples up to the last on-time one; once kPauseConfirm pending frames in a row are late by the
// same amount, the counter lost ΔN = round((min pending o − floor)/T̂) periods and the pending
// samples are re-indexed by ΔN (the pause becomes a counted gap).
//
// Speed: least-squares slope of φ on n over the samples within `window` of the last on-time
// one, and at least its min_samples newest (a window in samples where few arrive), over T̂:
//   W = Σ(n − n̄)(φ − φ̄) / Σ(n − n̄)² / T̂.
// Bias: none from d (n is exact; d enters only T̂, whose error is random, zero-mean, ~0.1 %).
// Lag: for φ quadratic in time (constant acceleration) the slope is the speed at the window's
// mean sample time n̄, so W lags the newest sample by T̂·(n_newest − n̄) (lag()): half the
// window plus any pending samples.
// No speed (valid() false): before the period is known (kClockSamples samples), after a
// restart until the window holds min_samples samples. A restart: the first sample, a baseline,
// and a receive gap longer than `gap` (the wheel was silent: its controller offline), so the
// motion across a gap never becomes a speed over a short window.
// Pure: stamps are passed in, no clocks, no allocation (fixed ring), no exceptions.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace diff_drive_can {

struct WheelSpeedEstimatorParameters {
  double window = 0.02;  ///< [s] span of the samples the slope is fitted over, > 0
  int min_samples = 3;   ///< [samples] the window holds at least this many (low rates), ≥ 2
  double gap = 0.1;      ///< [s] a receive gap longer than this restarts (feedback_timeout), > 0

  /// One message per invalid parameter, `prefix` + key (parameter_check.h); empty when valid.
  std::vector<std::string> validate(const std::string& prefix = "") const;
};

class WheelSpeedEstimator {
 public:
  /// Samples the clock fit and the speed window look back over (128: 0.64 s at 200 Hz).
  static constexpr std::size_t kCapacity = 128;
  /// Samples before T̂ is trusted at the first start (σ_T ≈ 2 % of T with 2 ms jitter; it is
  /// 0.1 % once the ring is full). A restart keeps T̂: the controller's period does not change.
  static constexpr std::size_t kClockSamples = 16;
  /// Late frames in a row that confirm a counter pause: a frame late by jitter alone is
  /// followed by an on-time one long before (16 frames are ≥ 5 bursts of 3; each burst's last
  /// frame is late with P < 0.7 %: P < 2·10⁻¹¹ for 16 in a row).
  static constexpr std::size_t kPauseConfirm = 16;
  /// On time: within this many mean delays of the floor (P(exponential > 5 means) = 0.7 %).
  static constexpr double kLateFactor = 5.0;

  /// @pre params.validate() is empty (checked at start-up).
  explicit WheelSpeedEstimator(
      const WheelSpeedEstimatorParameters& params = WheelSpeedEstimatorParameters());

  /// One accepted feedback sample: wheel angle phi [rad], the frame's rolling counter, its
  /// receive stamp [ns, any clock, the same for every sample]; baseline: the angle does not
  /// continue the previous ones (a restart). A counter equal to the previous one is a
  /// duplicate and ignored.
  void add(double phi, uint8_t counter, int64_t stamp_ns, bool baseline);

  bool valid() const { return valid_; }    ///< speed() and lag() hold a measurement
  double speed() const { return speed_; }  ///< [rad/s], 0 unless valid()
  /// [s] speed() is the speed this long before the newest sample was taken
  double lag() const { return lag_; }
  bool periodKnown() const { return period_ > 0.0; }
  double period() const { return period_; }        ///< T̂ [s], 0 until known
  uint64_t restarts() const { return restarts_; }  ///< first sample, baselines, gaps
  uint64_t pauses() const { return pauses_; }      ///< counter pauses found and re-indexed

 private:
  struct Sample {
    int64_t n;         ///< unwrapped counter [periods]
    int64_t stamp_ns;  ///< receive stamp [ns]
    double phi;        ///< [rad]
  };
  Sample& at(std::size_t i) { return ring_[(begin_ + i) % kCapacity]; }  ///< 0 = oldest
  const Sample& at(std::size_t i) const { return ring_[(begin_ + i) % kCapacity]; }
  /// A new segment from this sample: no speed until the window holds min_samples.
  void restart(double phi, uint8_t counter, int64_t stamp_ns);
  /// T̂ from samples [0, count): the lower envelope of the stamps over n (least-squares slope,
  /// then the line through the least-delayed sample of each half); false when n does not spread.
  bool fitPeriod(std::size_t count, double& period) const;
  /// Index of the last on-time sample; re-indexes a confirmed pause first.
  std::size_t lastOnTime();
  void updateSpeed(std::size_t last);

  WheelSpeedEstimatorParameters params_;
  std::array<Sample, kCapacity> ring_{};
  std::size_t begin_ = 0, size_ = 0;
  uint8_t last_counter_ = 0;
  double period_ = 0.0;
  double floor_ =
      0.0;  ///< [s] the on-time offset a relative to the ring's first sample (lastOnTime)
  std::size_t period_samples_ = 0;  ///< samples T̂ was fitted from (a refit needs as many)
  bool valid_ = false;
  double speed_ = 0.0, lag_ = 0.0;
  uint64_t restarts_ = 0, pauses_ = 0;
};

}  // namespace diff_drive_can
