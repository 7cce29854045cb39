// One wheel's speed from encoder samples on the controller's counter clock (see
// wheel_speed_estimator.h): T̂ and the on-time floor from the stamps, LS slope of φ on n.
#include "diff_drive_can/wheel_speed_estimator.h"

#include <algorithm>
#include <cmath>

#include "diff_drive_can/parameter_check.h"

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
  // Centred sums relative to the first sample: n and t stay small, no cancellation.
  const Sample& first = at(0);
  double sn = 0, st = 0;
  for (std::size_t i = 0; i < count; ++i) {
    sn += static_cast<double>(at(i).n - first.n);
    st += kNanosecond * static_cast<double>(at(i).stamp_ns - first.stamp_ns);
  }
  const double n_mean = sn / count, t_mean = st / count;
  double snn = 0, snt = 0;
  for (std::size_t i = 0; i < count; ++i) {
    const double dn = static_cast<double>(at(i).n - first.n) - n_mean;
    const double dt = kNanosecond * static_cast<double>(at(i).stamp_ns - first.stamp_ns) - t_mean;
    snn += dn * dn;
    snt += dn * dt;
  }
  if (!(snn > 0.0) || !(snt > 0.0)) return false;
  period = snt / snn;
  return true;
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
  speed_ = snp / snn / period_;
  // n̄ = n_end + n_mean; the newest sample (pending ones included) is at_(size_ − 1).n.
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
  }
  // A frame received earlier than its counter allows (o below the floor by more than T̂/2:
  // the counter ran ahead, e.g. more than 255 frames lost) cannot continue the clock.
  if (size_ > 1) {
    const Sample& first = at(0);
    double floor = 0.0;
    for (std::size_t i = 1; i + 1 < size_; ++i) {
      floor = std::min(floor, kNanosecond * static_cast<double>(at(i).stamp_ns - first.stamp_ns) -
                                  period_ * static_cast<double>(at(i).n - first.n));
    }
    const double o = kNanosecond * static_cast<double>(stamp_ns - first.stamp_ns) -
                     period_ * static_cast<double>(next.n - first.n);
    if (o < floor - 0.5 * period_) {
      restart(phi, counter, stamp_ns);
      return;
    }
  }
  const std::size_t last = lastOnTime();
  double period = 0.0;
  if (last + 1 >= kClockSamples && fitPeriod(last + 1, period)) period_ = period;
  updateSpeed(last);
}

}  // namespace diff_drive_can
