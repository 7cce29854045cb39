// Voltage and encoder samples from kernel-stamped bus frames, feedback on the counter clock
// (see bus_record.h).
#include "diff_drive_can/core/identification/bus_record.h"

#include <algorithm>
#include <cmath>

namespace diff_drive_can {

namespace {

struct Feedback {
  double t_r;     ///< receive stamp [s since the first frame]
  int64_t n;      ///< unwrapped counter
  int64_t ticks;  ///< unwrapped encoder count
  double phi;     ///< [rad]
  double t_s;     ///< sample time [s], from the clock fit
};

/// Frames a counter pause must outlast to be told from a burst of late frames (a burst ends
/// with a frame that is on time; motor_sim's catch-up bursts are at most 10 frames).
constexpr std::size_t kPauseWindow = 32;
/// [s] ... and every frame received within this time of the one looked at.
constexpr double kPauseWindowTime = 0.25;
/// At the ends of a segment a pause is looked for in windows of at least this many frames.
constexpr std::size_t kMinPauseWindow = 8;

/// LS slope [s per count] of the lower envelope of the stamps on n over f[begin, end): in each
/// block (kPauseWindow frames, and those received within kPauseWindowTime) the one with the least
/// delay under the period T0 (the delays' distribution changes with the load, its lower envelope
/// does not), one common slope with an offset of its own per stretch between the re-indexed pauses
/// `starts` (a pause leaves a fraction of a period). T0 when the envelope does not spread.
double periodFit(const std::vector<Feedback>& f, std::size_t begin, std::size_t end, double T0,
                 std::vector<std::size_t> starts) {
  starts.push_back(begin);
  starts.push_back(end);
  std::sort(starts.begin(), starts.end());
  double snn = 0, snt = 0;
  for (std::size_t j = 0; j + 1 < starts.size(); ++j) {
    std::vector<std::size_t> envelope;
    for (std::size_t b = starts[j]; b < starts[j + 1]; b += kPauseWindow) {
      std::size_t best = b;
      auto o = [&](std::size_t i) {
        return f[i].t_r - T0 * static_cast<double>(f[i].n - f[begin].n);
      };
      for (std::size_t i = b; i < std::min(starts[j + 1], b + kPauseWindow); ++i) {
        if (o(i) < o(best)) best = i;
      }
      envelope.push_back(best);
    }
    if (envelope.size() < 2) continue;
    double sn = 0, st = 0;
    for (std::size_t i : envelope) {
      sn += static_cast<double>(f[i].n - f[begin].n);
      st += f[i].t_r - f[begin].t_r;
    }
    const double n_mean = sn / envelope.size(), t_mean = st / envelope.size();
    for (std::size_t i : envelope) {
      const double dn = static_cast<double>(f[i].n - f[begin].n) - n_mean;
      snn += dn * dn;
      snt += dn * (f[i].t_r - f[begin].t_r - t_mean);
    }
  }
  return snn > 0 && snt > 0 ? snt / snn : T0;
}

/// Re-indexes counter pauses in f[begin, end) with period T: where the least delay of the
/// frames from k on (o = t_r − T·n, over kPauseWindow frames) exceeds that of the frames
/// before k by more than T/2, the counter missed ΔN = round(step/T) periods there (a frame
/// the controller did not send, a schedule restarted after a stall); n from k on += ΔN.
/// Frames merely late (jitter, a burst) are followed by an on-time one within the window.
/// `starts` gets the index of every re-indexed pause.
std::size_t reindexPauses(std::vector<Feedback>& f, std::size_t begin, std::size_t end, double T,
                          std::vector<std::size_t>& starts) {
  std::size_t pauses = 0;
  auto o = [&](std::size_t i) { return f[i].t_r - T * static_cast<double>(f[i].n - f[begin].n); };
  for (std::size_t k = begin + kMinPauseWindow; k + kMinPauseWindow <= end; ++k) {
    // kPauseWindow frames each side, and every frame received within kPauseWindowTime of
    // frame k: a burst shares its receive instant with its last, on-time, frame.
    std::size_t back = k >= begin + kPauseWindow ? k - kPauseWindow : begin;
    while (back > begin && f[k].t_r - f[back - 1].t_r <= kPauseWindowTime) --back;
    std::size_t ahead = std::min(end, k + kPauseWindow);
    while (ahead < end && f[ahead].t_r - f[k].t_r <= kPauseWindowTime) ++ahead;
    double before = INFINITY, after = INFINITY;
    for (std::size_t i = back; i < k; ++i) before = std::min(before, o(i));
    for (std::size_t i = k; i < ahead; ++i) after = std::min(after, o(i));
    const int64_t dN = std::llround((after - before) / T);
    if (dN == 0) continue;
    for (std::size_t i = k; i < end; ++i) f[i].n += dN;
    starts.push_back(k);
    ++pauses;
  }
  return pauses;
}

/// Fits the counter clock of one wheel's frames, per segment (split at receive gaps longer
/// than params.gap); re-indexes counter pauses; drops short segments.
std::vector<Feedback> timedByCounter(std::vector<Feedback> f, const BusRecordParameters& params,
                                     std::size_t& segments, double& period, double& delay_p99,
                                     std::size_t& pauses) {
  std::vector<Feedback> out;
  std::vector<double> delays;
  std::size_t longest = 0;
  std::size_t begin = 0;
  for (std::size_t k = 1; k <= f.size(); ++k) {
    if (k < f.size() && f[k].t_r - f[k - 1].t_r <= params.gap) continue;
    const std::size_t count = k - begin;
    if (count >= params.min_segment_samples) {
      // T from the median of long-baseline steps first (robust to the pauses, and a step over
      // kPauseWindow frames carries 1/kPauseWindow of the jitter), then twice: re-index, refit.
      const std::size_t L = std::min<std::size_t>(kPauseWindow, count - 1);
      std::vector<double> steps;
      for (std::size_t i = begin; i + L < k; ++i) {
        steps.push_back((f[i + L].t_r - f[i].t_r) / static_cast<double>(f[i + L].n - f[i].n));
      }
      std::nth_element(steps.begin(), steps.begin() + steps.size() / 2, steps.end());
      double T = steps[steps.size() / 2];
      std::vector<std::size_t> starts;
      for (int pass = 0; pass < 2 && T > 0; ++pass) {
        pauses += reindexPauses(f, begin, k, T, starts);
        T = periodFit(f, begin, k, T, starts);
      }
      if (T > 0) {
        // A pause is rarely a whole number of periods (a schedule restarted at any instant):
        // the floor a is taken per stretch between pauses.
        starts.push_back(begin);
        starts.push_back(k);
        std::sort(starts.begin(), starts.end());
        starts.erase(std::unique(starts.begin(), starts.end()), starts.end());
        for (std::size_t j = 0; j + 1 < starts.size(); ++j) {
          double floor = INFINITY;
          for (std::size_t i = starts[j]; i < starts[j + 1]; ++i) {
            floor = std::min(floor, f[i].t_r - T * static_cast<double>(f[i].n - f[begin].n));
          }
          for (std::size_t i = starts[j]; i < starts[j + 1]; ++i) {
            f[i].t_s = floor + T * static_cast<double>(f[i].n - f[begin].n);
            delays.push_back(f[i].t_r - f[i].t_s);
            out.push_back(f[i]);
          }
        }
        ++segments;
        if (count > longest) {
          longest = count;
          period = T;
        }
      }
    }
    begin = k;
  }
  if (!delays.empty()) {
    std::sort(delays.begin(), delays.end());
    delay_p99 = delays[std::min(delays.size() - 1, delays.size() * 99 / 100)];
  }
  return out;
}

}  // namespace

BusRecord busRecord(const std::vector<CandumpRecord>& frames, const BusRecordParameters& params) {
  BusRecord r;
  if (frames.empty()) return r;
  const double t0 = frames.front().timestamp;
  const std::array<uint8_t, 2> nodes{{params.right_node_id, params.left_node_id}};
  std::array<std::vector<Feedback>, 2> feedback;
  std::array<uint8_t, 2> last_counter{{0, 0}};
  std::array<int64_t, 2> n{{0, 0}};
  Eigen::Vector2d E = Eigen::Vector2d::Zero();
  for (const CandumpRecord& rec : frames) {
    const double t = rec.timestamp - t0;
    bool used = false;
    for (int i = 0; i < 2; ++i) {
      protocol::VoltageCommand c;
      if (protocol::decodeCommand(rec.frame, nodes[i], c) == protocol::CodecStatus::ok) {
        E(i) = c.enable && !c.brake ? c.voltage : 0.0;
        r.voltages.push_back({t, E});
        ++r.stats.command_frames;
        used = true;
        break;
      }
      protocol::EncoderFeedback fb;
      if (protocol::decodeFeedback(rec.frame, nodes[i], fb) == protocol::CodecStatus::ok) {
        std::vector<Feedback>& w = feedback[i];
        const uint8_t dc = static_cast<uint8_t>(fb.counter - last_counter[i]);
        if (!w.empty() && dc == 0) {  // a duplicate
          used = true;
          break;
        }
        n[i] = w.empty() ? 0 : n[i] + dc;
        last_counter[i] = fb.counter;
        // Ticks unwrapped across the int32 wrap by the smallest step (modulo 2^32).
        int64_t ticks = fb.ticks;
        if (!w.empty()) {
          const uint32_t step = static_cast<uint32_t>(fb.ticks) -
                                static_cast<uint32_t>(static_cast<int32_t>(w.back().ticks));
          ticks = w.back().ticks + static_cast<int32_t>(step);
        }
        w.push_back({t, n[i], ticks, static_cast<double>(ticks) / params.ticks_per_rad[i], 0.0});
        ++r.stats.feedback_frames;
        used = true;
        break;
      }
    }
    if (!used) ++r.stats.other_frames;
  }
  std::array<std::vector<Feedback>, 2> timed;
  for (int i = 0; i < 2; ++i) {
    timed[i] = timedByCounter(feedback[i], params, r.stats.segments[i], r.stats.period[i],
                              r.stats.delay_p99[i], r.stats.pauses[i]);
  }
  // The left angle at each right sample time, interpolated between the left samples around it
  // (at most 1.5 left periods apart, both in one segment).
  const std::vector<Feedback>& right = timed[0];
  const std::vector<Feedback>& left = timed[1];
  const double max_span = 1.5 * r.stats.period[1];
  std::size_t j = 0;
  for (const Feedback& s : right) {
    while (j + 1 < left.size() && left[j + 1].t_s < s.t_s) ++j;
    if (j + 1 >= left.size() || left[j].t_s > s.t_s) continue;
    const Feedback& a = left[j];
    const Feedback& b = left[j + 1];
    if (b.t_s - a.t_s > max_span || b.t_s <= a.t_s) continue;
    const double f = (s.t_s - a.t_s) / (b.t_s - a.t_s);
    r.encoders.push_back({s.t_s, Eigen::Vector2d(s.phi, a.phi + f * (b.phi - a.phi))});
  }
  r.stats.paired = r.encoders.size();
  return r;
}

}  // namespace diff_drive_can
