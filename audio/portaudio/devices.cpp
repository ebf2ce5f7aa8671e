// audio/portaudio/devices.cpp — `periscope audio --list`: PortAudio's devices as a table.
#include "audio/devices.h"

#include <cstdio>

#include "audio/portaudio/pa_common.h"

namespace periscope::audio {

core::Result<std::vector<DeviceInfo>> listDevices(HostApi host_api,
                                                  const std::string& jack_client_name) {
  auto session = pa::Session::open(jack_client_name);
  if (!session) return session.error();
  auto api = pa::resolveHostApi(host_api);
  if (!api) return api.error();
  std::vector<DeviceInfo> out;
  for (PaDeviceIndex d = 0; d < Pa_GetDeviceCount(); ++d) {
    const PaDeviceInfo* i = Pa_GetDeviceInfo(d);
    if (!i || (*api >= 0 && i->hostApi != *api)) continue;
    const PaHostApiInfo* h = Pa_GetHostApiInfo(i->hostApi);
    DeviceInfo info;
    info.index = d;
    info.name = i->name;
    info.host_api = h->name;
    info.max_input_channels = i->maxInputChannels;
    info.max_output_channels = i->maxOutputChannels;
    info.default_rate_hz = i->defaultSampleRate;
    info.default_low_input_latency_ms = 1e3 * i->defaultLowInputLatency;
    info.default_low_output_latency_ms = 1e3 * i->defaultLowOutputLatency;
    info.default_input = h->defaultInputDevice == d;
    info.default_output = h->defaultOutputDevice == d;
    out.push_back(std::move(info));
  }
  return out;
}

std::string formatDeviceTable(const std::vector<DeviceInfo>& devices) {
  std::string s = "index  in  out  rate_hz  low_in_ms  low_out_ms  host api / name\n";
  char line[512];
  for (const auto& d : devices) {
    std::snprintf(line, sizeof line, "%5d  %2d  %3d  %7.0f  %9.2f  %10.2f  %s / %s%s%s\n", d.index,
                  d.max_input_channels, d.max_output_channels, d.default_rate_hz,
                  d.default_low_input_latency_ms, d.default_low_output_latency_ms,
                  d.host_api.c_str(), d.name.c_str(), d.default_input ? " [default in]" : "",
                  d.default_output ? " [default out]" : "");
    s += line;
  }
  if (devices.empty()) s += "(no devices)\n";
  return s;
}

}  // namespace periscope::audio
