// Voltage and encoder samples from kernel-stamped bus frames, feedback on the counter clock
// (see bus_record.h).
#include "diff_drive_can/bus_record.h"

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

/// Fits the counter clock of one wheel's frames, per segment; drops short segments.
std::vector<Feedback> timedByCounter(std::vector<Feedback> f, const BusRecordParameters& params,
                                     std::size_t& segments, double& period, double& delay_p99) {
  std::vector<Feedback> out;
  std::vector<double> delays;
  std::size_t longest = 0;
  std::size_t begin = 0;
  for (std::size_t k = 1; k <= f.size(); ++k) {
    if (k < f.size() && f[k].t_r - f[k - 1].t_r <= params.gap) continue;
    const std::size_t count = k - begin;
    if (count >= params.min_segment_samples) {
      double sn = 0, st = 0;
      for (std::size_t i = begin; i < k; ++i) {
        sn += static_cast<double>(f[i].n - f[begin].n);
        st += f[i].t_r - f[begin].t_r;
      }
      const double n_mean = sn / count, t_mean = st / count;
      double snn = 0, snt = 0;
      for (std::size_t i = begin; i < k; ++i) {
        const double dn = static_cast<double>(f[i].n - f[begin].n) - n_mean;
        snn += dn * dn;
        snt += dn * (f[i].t_r - f[begin].t_r - t_mean);
      }
      if (snn > 0 && snt > 0) {
        const double T = snt / snn;
        double floor = INFINITY;
        for (std::size_t i = begin; i < k; ++i) {
          floor = std::min(floor, f[i].t_r - T * static_cast<double>(f[i].n - f[begin].n));
        }
        for (std::size_t i = begin; i < k; ++i) {
          f[i].t_s = floor + T * static_cast<double>(f[i].n - f[begin].n);
          delays.push_back(f[i].t_r - f[i].t_s);
          out.push_back(f[i]);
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
                              r.stats.delay_p99[i]);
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
