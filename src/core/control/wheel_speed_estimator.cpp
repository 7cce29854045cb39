// One wheel's speed from encoder samples on the controller's counter clock (see
// wheel_speed_estimator.h): T̂ and the on-time floor from the stamps, LS slope of φ on n.
#include "diff_drive_can/core/control/wheel_speed_estimator.h"

#include <algorithm>
#include <cmath>

#include "diff_drive_can/core/parameter_check.h"

namespace diff_drive_can {

namespace {
constexpr double kNanosecond = 1e-9;  ///< [s/ns]
}  // namespace

std::vector<std::string> WheelSpeedEstimatorParameters::validate(const std::string& prefix) const {
  ParameterCheck c(prefix);
  c.positive("window", window);
  c.inRange("min_samples", min_samples, 2, static_cast<int64_t>(WheelSpeedEstimator::kCapacity));
  c.positive("gap", gap);
  return c.errors();
}

WheelSpeedEstimator::WheelSpeedEstimator(const WheelSpeedEstimatorParameters& params)
    : params_(params) {}

void WheelSpeedEstimator::restart(double phi, uint8_t counter, int64_t stamp_ns) {
  begin_ = 0;
  ring_[0] = Sample{0, stamp_ns, phi};
  size_ = 1;
  last_counter_ = counter;
  valid_ = false;
  speed_ = 0.0;
  lag_ = 0.0;
  ++restarts_;
}

bool WheelSpeedEstimator::fitPeriod(std::size_t count, double& period) const {
  if (count < 4) return false;
  // Relative to the first sample: n and t stay small, no cancellation.
  const Sample& first = at(0);
  auto n_of = [&](std::size_t i) { return static_cast<double>(at(i).n - first.n); };
  auto t_of = [&](std::size_t i) {
    return kNanosecond * static_cast<double>(at(i).stamp_ns - first.stamp_ns);
  };
  // T₀: least-squares slope of t_r on n. Delays d ≥ 0 bias it where they are not spread evenly
  // over n: a burst delivered at one instant after a stall holds samples late by up to the
  // stall, all at one end (10 late samples of 128 tilt it by 1.3 %).
  double sn = 0, st = 0;
  for (std::size_t i = 0; i < count; ++i) {
    sn += n_of(i);
    st += t_of(i);
  }
  const double n_mean = sn / count, t_mean = st / count;
  double snn = 0, snt = 0;
  for (std::size_t i = 0; i < count; ++i) {
    snn += (n_of(i) - n_mean) * (n_of(i) - n_mean);
    snt += (n_of(i) - n_mean) * (t_of(i) - t_mean);
  }
  if (!(snn > 0.0) || !(snt > 0.0)) return false;
  const double T0 = snt / snn;
  // T̂: the slope of the lower envelope, t_r = a + T·n for the frames with the least delay.
  // The least offset o = t_r − T₀·n in each half of the samples is a frame sent almost at once
  // (d ≈ 0 whatever the other frames' delays); the line through the two is free of d's
  // distribution: for exponential delays of mean d̄ the two minima are within ~2·d̄/(count/2) of
  // a, so σ_T ≈ d̄/count²·8 (0.02 % of 5 ms for a 2 ms mean over 128 samples).
  const std::size_t half = count / 2;
  std::size_t i1 = 0, i2 = half;
  for (std::size_t i = 0; i < count; ++i) {
    const double o = t_of(i) - T0 * n_of(i);
    std::size_t& best = i < half ? i1 : i2;
    if (o < t_of(best) - T0 * n_of(best)) best = i;
  }
  const double dn = n_of(i2) - n_of(i1);
  period = T0;
  if (dn > 0.0) period += ((t_of(i2) - T0 * n_of(i2)) - (t_of(i1) - T0 * n_of(i1))) / dn;
  return period > 0.0;
}

std::size_t WheelSpeedEstimator::lastOnTime() {
  // o_i = t_r,i − T̂·n_i relative to the first sample [s]; the floor is the on-time offset.
  const Sample& first = at(0);
  auto offset = [&](std::size_t i) {
    return kNanosecond * static_cast<double>(at(i).stamp_ns - first.stamp_ns) -
           period_ * static_cast<double>(at(i).n - first.n);
  };
  for (int pass = 0; pass < 2; ++pass) {
    double floor = offset(0);
    for (std::size_t i = 1; i < size_; ++i) floor = std::min(floor, offset(i));
    floor_ = floor;
    // On time: within max(T̂/2, kLateFactor × the mean delay above the floor of the samples
    // before the newest kPauseConfirm) of the floor.
    double excess = 0.0;
    const std::size_t older = size_ > kPauseConfirm ? size_ - kPauseConfirm : 0;
    for (std::size_t i = 0; i < older; ++i) excess += offset(i) - floor;
    const double tolerance =
        std::max(0.5 * period_, older > 0 ? kLateFactor * excess / older : 0.0);
    std::size_t last = size_ - 1;
    while (last > 0 && offset(last) > floor + tolerance) --last;
    const std::size_t pending = size_ - 1 - last;
    if (pending < kPauseConfirm || pass == 1) return last;
    // kPauseConfirm frames in a row late by the same minimum: the counter paused; the
    // pending samples were sampled ΔN periods later than their counter says.
    double pending_floor = offset(last + 1);
    for (std::size_t i = last + 2; i < size_; ++i)
      pending_floor = std::min(pending_floor, offset(i));
    const int64_t dN = std::llround((pending_floor - floor) / period_);
    if (dN < 1) return last;
    for (std::size_t i = last + 1; i < size_; ++i) at(i).n += dN;
    ++pauses_;
  }
  return size_ - 1;
}

void WheelSpeedEstimator::updateSpeed(std::size_t last) {
  valid_ = false;
  speed_ = 0.0;
  lag_ = 0.0;
  // The window: the samples within `window` seconds (in periods) of the last on-time one, and
  // at least its min_samples newest ones where fewer samples arrive (a low rate, bursts, a
  // loop that sees every other sample).
  if (last + 1 < static_cast<std::size_t>(params_.min_samples)) return;
  const int64_t span = static_cast<int64_t>(std::ceil(params_.window / period_));
  const int64_t n_end = at(last).n;
  std::size_t first = last + 1 - static_cast<std::size_t>(params_.min_samples);
  while (first > 0 && at(first - 1).n >= n_end - span) --first;
  const std::size_t count = last - first + 1;
  double sn = 0, sp = 0;
  for (std::size_t i = first; i <= last; ++i) {
    sn += static_cast<double>(at(i).n - n_end);
    sp += at(i).phi - at(last).phi;
  }
  const double n_mean = sn / count, p_mean = sp / count;
  double snn = 0, snp = 0;
  for (std::size_t i = first; i <= last; ++i) {
    const double dn = static_cast<double>(at(i).n - n_end) - n_mean;
    snn += dn * dn;
    snp += dn * (at(i).phi - at(last).phi - p_mean);
  }
  if (!(snn > 0.0)) return;
  // Sample times on the controller's clock, relative to the first sample: t_s = floor + T̂·n
  // (the on-time offset a is the floor). A speed is as old as its samples were when the
  // newest frame arrived: when the last one it uses was sampled more than `gap` before that,
  // it is as old as feedback the base calls lost: no speed. (No restart: a pause can still be
  // confirmed and re-indexed.) Pending samples are timed by their stamps here, not by their
  // counters, which a paused counter undercounts.
  const Sample& origin = at(0);
  const double newest_rx_s =
      kNanosecond * static_cast<double>(at(size_ - 1).stamp_ns - origin.stamp_ns);
  const double n_end_rel = static_cast<double>(n_end - origin.n);
  // A segment received at one instant (a burst after a restart) cannot say when its samples
  // were taken: each looks on time against the others, the floor is unknown. No speed until
  // a frame arrives on its own, at least T̂/2 after the segment's first.
  if (kNanosecond * static_cast<double>(at(last).stamp_ns - origin.stamp_ns) < 0.5 * period_) {
    return;
  }
  if (newest_rx_s - (floor_ + period_ * n_end_rel) > params_.gap) return;
  speed_ = snp / snn / period_;
  // The slope is the speed at the window's mean sample n̄ = n_end + n_mean: it lags the newest
  // sample by T̂·(n_newest − n̄), the window's own lag (half of it, plus pending samples). Not
  // the delivery delay: the loop predicts the lag away with the reference's acceleration, a
  // prediction for the window's few milliseconds, not for a frame a stall kept back.
  lag_ = period_ * (static_cast<double>(at(size_ - 1).n - n_end) - n_mean);
  valid_ = std::isfinite(speed_);
  if (!valid_) speed_ = 0.0;
}

void WheelSpeedEstimator::add(double phi, uint8_t counter, int64_t stamp_ns, bool baseline) {
  if (!std::isfinite(phi)) return;
  const int64_t gap_ns = std::llround(params_.gap / kNanosecond);
  if (baseline || size_ == 0 || stamp_ns - at(size_ - 1).stamp_ns > gap_ns) {
    restart(phi, counter, stamp_ns);
    return;
  }
  const uint8_t dc = static_cast<uint8_t>(counter - last_counter_);
  if (dc == 0) return;  // a duplicate frame
  const Sample next{at(size_ - 1).n + dc, stamp_ns, phi};
  if (size_ == kCapacity) {
    begin_ = (begin_ + 1) % kCapacity;
    --size_;
  }
  at(size_) = next;
  ++size_;
  last_counter_ = counter;

  if (!periodKnown()) {
    if (size_ < kClockSamples || !fitPeriod(size_, period_)) {
      period_ = 0.0;
      return;
    }
    period_samples_ = size_;
  }
  // A frame received earlier than its counter allows (o below the floor by more than T̂/2:
  // the counter ran ahead, e.g. more than 255 frames lost) cannot continue the clock. Only a
  // floor from kClockSamples samples is the on-time offset: just after a restart the first
  // samples may all be late (a burst delivered at one instant: its k-th frame is k·T̂ "early"
  // against the first), so there only a frame more than `gap` early is impossible.
  if (size_ > 1) {
    const double margin = size_ > kClockSamples ? 0.5 * period_ : params_.gap;
    const Sample& first = at(0);
    double floor = 0.0;
    for (std::size_t i = 1; i + 1 < size_; ++i) {
      floor = std::min(floor, kNanosecond * static_cast<double>(at(i).stamp_ns - first.stamp_ns) -
                                  period_ * static_cast<double>(at(i).n - first.n));
    }
    const double o = kNanosecond * static_cast<double>(stamp_ns - first.stamp_ns) -
                     period_ * static_cast<double>(next.n - first.n);
    if (o < floor - margin) {
      restart(phi, counter, stamp_ns);
      return;
    }
  }
  const std::size_t last = lastOnTime();
  // T̂ from at least as many samples as the current one: the controller's period does not
  // change, so a restart keeps it until the new segment holds as many.
  double period = 0.0;
  if (last + 1 >= std::max(kClockSamples, period_samples_) && fitPeriod(last + 1, period)) {
    period_ = period;
    period_samples_ = last + 1;
  }
  updateSpeed(last);
}

}  // namespace diff_drive_can
