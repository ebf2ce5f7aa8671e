// audio/jack_patch.h — a small JACK client for wiring ports (loopbacks for tests and
// --measure-latency).
//
// Connects to the server named by JACK_DEFAULT_SERVER (or the default one); never starts a
// server. Control thread only; it registers no ports and has no process callback.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/result.h"

namespace periscope::audio {

class JackPatchbay {
 public:
  static core::Result<std::unique_ptr<JackPatchbay>> open(const std::string& client_name);
  ~JackPatchbay();
  JackPatchbay(const JackPatchbay&) = delete;
  JackPatchbay& operator=(const JackPatchbay&) = delete;

  // Full port names matching the regular expression, e.g. "^periscope.*:out_".
  std::vector<std::string> ports(const std::string& regex) const;
  core::Status connect(const std::string& source, const std::string& destination);
  core::Status disconnect(const std::string& source, const std::string& destination);
  // Connects each `<client>:out_N` to `<client>:in_N` for a PortAudio client whose name starts
  // with `pa_client_prefix`, and removes every other connection into those inputs.
  core::Status loopPortAudioClient(const std::string& pa_client_prefix);

 private:
  struct Impl;
  explicit JackPatchbay(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace periscope::audio
