// Hands a parameter set from one writer thread (e.g. the dynamic_reconfigure callback) to the
// control loop, which takes it between two periods. Two copies: the pending set here, written
// by publish(), and the loop's own (the `T&` it passes to take()), which only the loop touches.
//   writer: publish(p)  — locks, copies p into pending, bumps the version
//   loop:   take(mine)  — at the start of a period: if the version moved and the lock is free
//                         (try_lock, never waits), copies pending into mine; else nothing
// The lock is held for one copy of T, never across a period, and the loop never blocks on it:
// when the writer is mid-copy the loop keeps its set and takes the new one a period later.
// A set published twice before the loop looks is taken once, the newest. T must be trivially
// copyable, so that neither side allocates (BaseControlLoopParameters is). ROS-free.
#pragma once

#include <atomic>
#include <cstdint>
#include <mutex>
#include <type_traits>

namespace diff_drive_can {

template <typename T>
class ParameterDoubleBuffer {
  static_assert(std::is_trivially_copyable<T>::value, "the copies must not allocate");

 public:
  /// Writer side: makes `params` the pending set (the newest publish wins). Blocks only for
  /// the copy the loop may be doing at that moment.
  void publish(const T& params) {
    std::lock_guard<std::mutex> lock(mutex_);
    pending_ = params;
    version_.store(version_.load(std::memory_order_relaxed) + 1, std::memory_order_release);
  }

  /// Loop side, between two periods: copies the pending set into `current` and returns true
  /// when one was published since the last take(); false (current untouched) when there is
  /// none or the writer holds the lock this instant. Wait-free for the loop.
  bool take(T& current) {
    if (version_.load(std::memory_order_acquire) == taken_version_) return false;
    std::unique_lock<std::mutex> lock(mutex_, std::try_to_lock);
    if (!lock.owns_lock()) return false;
    current = pending_;
    taken_version_ = version_.load(std::memory_order_relaxed);
    return true;
  }

  /// Sets published so far (the writer's count; for tests and diagnostics).
  uint64_t published() const { return version_.load(std::memory_order_acquire); }

 private:
  std::mutex mutex_;
  T pending_{};
  std::atomic<uint64_t> version_{0};
  uint64_t taken_version_ = 0;  ///< the loop's own: the version it last copied
};

}  // namespace diff_drive_can
