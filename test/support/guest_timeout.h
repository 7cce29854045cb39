// The one deadline the rostests give a condition that depends on nodes coming up and messages
// flowing (not on physics): sized for user-mode-linux, where a roscpp hand-off can take 33 ms at
// p99 and a node's start-up several seconds. A passing test never waits for it.
#pragma once

namespace diff_drive_can {
namespace test {

constexpr double kGuestTimeout = 90.0;  ///< [s]

}  // namespace test
}  // namespace diff_drive_can
