// audio/portaudio/pa_common.cpp — PortAudio session, host API and device lookup.
#include "audio/portaudio/pa_common.h"

#include <alsa/asoundlib.h>
#if PERISCOPE_WITH_JACK
#include <jack/jack.h>
#endif
#include <pa_jack.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>
#include <cstdarg>
#include <cstdio>
#include <mutex>

namespace periscope::audio::pa {

std::string paError(PaError e) {
  std::string s = Pa_GetErrorText(e);
  if (e == paUnanticipatedHostError) {
    const PaHostErrorInfo* h = Pa_GetLastHostErrorInfo();
    if (h && h->errorText) s += std::string(" (") + h->errorText + ")";
  }
  return s;
}

namespace {

// ALSA and JACK print their own diagnostics on stderr: on a machine without a sound card or a
// JACK server that is hundreds of lines per PortAudio initialisation, none of them actionable
// (Periscope reports the failure that matters itself). Routed into the log at debug level.
void alsaToLog(const char* file, int line, const char* function, int err, const char* fmt, ...) {
  char text[512];
  va_list args;
  va_start(args, fmt);
  std::vsnprintf(text, sizeof text, fmt, args);
  va_end(args);
  if (err != 0) {
    spdlog::debug("ALSA: {}:{} ({}): {}: {}", file ? file : "?", line, function ? function : "?",
                  text, snd_strerror(err));
  } else {
    spdlog::debug("ALSA: {}:{} ({}): {}", file ? file : "?", line, function ? function : "?", text);
  }
}

#if PERISCOPE_WITH_JACK
void jackErrorToLog(const char* text) {
  spdlog::debug("JACK: {}", text ? text : "");
}
void jackInfoToLog(const char* text) {
  spdlog::debug("JACK (info): {}", text ? text : "");
}
#endif

}  // namespace

void routeLibraryMessagesToLog() {
  static std::once_flag once;
  std::call_once(once, [] {
    snd_lib_error_set_handler(&alsaToLog);
#if PERISCOPE_WITH_JACK
    jack_set_error_function(&jackErrorToLog);
    jack_set_info_function(&jackInfoToLog);
#endif
  });
}

core::Result<std::unique_ptr<Session>> Session::open(const std::string& jack_client_name) {
  // Both must precede Pa_Initialize: ALSA and JACK speak while the host APIs scan for devices,
  // and the JACK host API opens its client there.
  routeLibraryMessagesToLog();
  PaJack_SetClientName(jack_client_name.c_str());
  const PaError e = Pa_Initialize();
  if (e != paNoError) return core::Error{"PortAudio initialisation failed: " + paError(e)};
  return std::unique_ptr<Session>(new Session());
}

Session::~Session() {
  Pa_Terminate();
}

core::Result<PaHostApiIndex> resolveHostApi(HostApi host_api) {
  if (host_api == HostApi::kDefault) return PaHostApiIndex{-1};
  const PaHostApiTypeId type = host_api == HostApi::kJack ? paJACK : paALSA;
  const PaHostApiIndex i = Pa_HostApiTypeIdToHostApiIndex(type);
  if (i < 0)
    return core::Error{"audio.host_api = \"" +
                       std::string(core::enumName(kHostApiNames, host_api)) +
                       "\": that host API is not available (for JACK: is a server running, "
                       "and JACK_DEFAULT_SERVER set if it is not the default one?)"};
  return i;
}

namespace {
std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}
}  // namespace

core::Result<ConfiguredDevices> openConfiguredDevices(const AudioConfig& c, int channels) {
  auto session = Session::open(c.jack_client_name);
  if (!session) return session.error();
  auto api = resolveHostApi(c.host_api);
  if (!api) return api.error();
  auto in = resolveDevice(c.input_device, *api, true, channels, "audio.input_device");
  if (!in) return in.error();
  auto out = resolveDevice(c.output_device, *api, false, channels, "audio.output_device");
  if (!out) return out.error();
  return ConfiguredDevices{std::move(*session), *in, *out};
}

std::string describeDevice(PaDeviceIndex d) {
  const PaDeviceInfo* info = Pa_GetDeviceInfo(d);
  if (!info) return "device " + std::to_string(d);
  // Built by appending: `"'" + std::string(...)` draws a false -Wrestrict from GCC 12 at -O3
  // (GCC bug 105329).
  std::string out = "'";
  out += info->name;
  out += "' (";
  out += Pa_GetHostApiInfo(info->hostApi)->name;
  out += ", index " + std::to_string(d) + ")";
  return out;
}

core::Result<PaDeviceIndex> resolveDevice(const std::string& spec, PaHostApiIndex api, bool input,
                                          int channels, const std::string& key) {
  const char* dir = input ? "input" : "output";
  auto usable = [&](PaDeviceIndex d) {
    const PaDeviceInfo* info = Pa_GetDeviceInfo(d);
    if (!info || (api >= 0 && info->hostApi != api)) return false;
    return (input ? info->maxInputChannels : info->maxOutputChannels) >= channels;
  };
  const int count = Pa_GetDeviceCount();
  if (count <= 0) return core::Error{key + ": no audio devices found (none connected?)"};
  if (spec.empty()) {
    PaDeviceIndex d = paNoDevice;
    if (api >= 0) {
      const PaHostApiInfo* h = Pa_GetHostApiInfo(api);
      d = input ? h->defaultInputDevice : h->defaultOutputDevice;
    } else {
      d = input ? Pa_GetDefaultInputDevice() : Pa_GetDefaultOutputDevice();
    }
    if (d == paNoDevice || !usable(d))
      return core::Error{key + " is empty but there is no default " + dir + " device with " +
                         std::to_string(channels) + " channels"};
    return d;
  }
  if (std::all_of(spec.begin(), spec.end(), [](unsigned char c) { return std::isdigit(c); })) {
    const int d = std::stoi(spec);
    if (d >= count) return core::Error{key + " = \"" + spec + "\": no device with that index"};
    if (!usable(d))
      return core::Error{key + " = \"" + spec + "\": " + describeDevice(d) + " has no " +
                         std::to_string(channels) + "-channel " + dir +
                         (api >= 0 ? " on the chosen host API" : "")};
    return d;
  }
  const std::string want = lower(spec);
  for (PaDeviceIndex d = 0; d < count; ++d)
    if (usable(d) && lower(Pa_GetDeviceInfo(d)->name).find(want) != std::string::npos) return d;
  return core::Error{key + " = \"" + spec + "\": no " + dir + " device with " +
                     std::to_string(channels) +
                     " channels has that in its name (see `periscope audio --list`)"};
}

}  // namespace periscope::audio::pa
