// audio/src/failure_reports.h — how often a failure that keeps repeating reaches the log: when it
// first happens, then at most once per repeat period (a minute) for as long as it lasts, with the
// count of attempts that failed quietly in between.
//
// The caller passes the time, so the policy is tested without waiting a minute. One thread.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "core/clock.h"

namespace periscope::audio {

class FailureReports {
 public:
  static constexpr core::DurationNs kDefaultRepeatNs = 60 * core::kNsPerS;
  explicit FailureReports(core::DurationNs repeat_ns = kDefaultRepeatNs) : repeat_ns_(repeat_ns) {}

  // The line to log for a failure `why` at `now_ns` (retries every `retry_period_ms`), or nullopt
  // when it is a repeat inside the period. A different `why` is news at once.
  std::optional<std::string> onFailure(const std::string& why, core::TimestampNs now_ns,
                                       int retry_period_ms);
  // The device works again: its next failure is news at once.
  void onRecovered() { last_why_.clear(); }

 private:
  core::DurationNs repeat_ns_;
  std::string last_why_;
  core::TimestampNs last_report_ns_ = 0;
  std::uint64_t quiet_repeats_ = 0;  // failures not reported since last_report_ns_
};

}  // namespace periscope::audio
