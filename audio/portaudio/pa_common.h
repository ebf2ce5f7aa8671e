// audio/portaudio/pa_common.h — PortAudio initialisation and device resolution (internal).
#pragma once

#include <portaudio.h>

#include <memory>
#include <string>

#include "audio/audio_config.h"
#include "core/result.h"

namespace periscope::audio::pa {

// Sends ALSA's and JACK's own stderr diagnostics to the log at debug level (idempotent;
// Session::open calls it before Pa_Initialize).
void routeLibraryMessagesToLog();

// Pa_Initialize for the object's lifetime (PortAudio counts nested initialisations).
class Session {
 public:
  static core::Result<std::unique_ptr<Session>> open(const std::string& jack_client_name);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

 private:
  Session() = default;
};

// -1 for "default" (every host API); an error if the named host API is not compiled in.
core::Result<PaHostApiIndex> resolveHostApi(HostApi host_api);

// Finds the device for `spec` ("" default, digits index, else case-insensitive name substring)
// among devices of `api` (-1: any) with at least `channels` in the given direction. `key` names
// the config key in errors (audio.input_device).
core::Result<PaDeviceIndex> resolveDevice(const std::string& spec, PaHostApiIndex api, bool input,
                                          int channels, const std::string& key);

// The session and the devices the configuration names (audio.host_api, audio.input_device,
// audio.output_device), each with at least `channels` channels in its direction. The session
// must outlive every stream opened on the devices.
struct ConfiguredDevices {
  std::unique_ptr<Session> session;
  PaDeviceIndex input = paNoDevice;
  PaDeviceIndex output = paNoDevice;
};
core::Result<ConfiguredDevices> openConfiguredDevices(const AudioConfig& c, int channels);

std::string describeDevice(PaDeviceIndex d);
std::string paError(PaError e);

}  // namespace periscope::audio::pa
