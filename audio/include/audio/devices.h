// audio/devices.h — PortAudio device listing and lookup by index or name substring.
//
// Every function here initialises PortAudio for its own duration (PortAudio counts
// Pa_Initialize calls; the device list is rescanned only when the count returns to zero, which
// is why a vanished device is retried by re-opening everything).
#pragma once

#include <string>
#include <vector>

#include "audio/audio_config.h"
#include "core/result.h"

namespace periscope::audio {

struct DeviceInfo {
  int index = -1;  // PortAudio device index (valid until PortAudio is re-initialised)
  std::string name;
  std::string host_api;  // "ALSA", "JACK Audio Connection Kit", ...
  int max_input_channels = 0;
  int max_output_channels = 0;
  double default_rate_hz = 0.0;
  double default_low_input_latency_ms = 0.0;  // what the host claims, not measured
  double default_low_output_latency_ms = 0.0;
  bool default_input = false;  // the host API's default input
  bool default_output = false;
};

// host_api: kDefault (every host API), kAlsa or kJack. The JACK client name applies when
// the listing connects to a JACK server.
core::Result<std::vector<DeviceInfo>> listDevices(HostApi host_api,
                                                  const std::string& jack_client_name);

// One line per device, for `periscope audio --list`.
std::string formatDeviceTable(const std::vector<DeviceInfo>& devices);

}  // namespace periscope::audio
