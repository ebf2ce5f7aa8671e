// audio/src/failure_reports.cpp — first report at once, repeats at most once per period.
#include "audio/src/failure_reports.h"

namespace periscope::audio {

std::optional<std::string> FailureReports::onFailure(const std::string& why,
                                                     core::TimestampNs now_ns,
                                                     int retry_period_ms) {
  if (why != last_why_) {
    last_why_ = why;
    last_report_ns_ = now_ns;
    quiet_repeats_ = 0;
    return why + " (retrying every " + std::to_string(retry_period_ms) +
           " ms; continuing without sound)";
  }
  if (now_ns - last_report_ns_ < repeat_ns_) {
    ++quiet_repeats_;
    return std::nullopt;
  }
  const std::uint64_t attempts = quiet_repeats_ + 1;
  last_report_ns_ = now_ns;
  quiet_repeats_ = 0;
  return "still no sound, " + std::to_string(attempts) + " more failed attempts: " + why;
}

}  // namespace periscope::audio
