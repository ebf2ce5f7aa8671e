// audio/portaudio/pa_stream.cpp — stream parameters, open with a named error, start.
#include "audio/portaudio/pa_stream.h"

#include "audio/chain.h"
#include "audio/portaudio/pa_common.h"

namespace periscope::audio::pa {

PaStreamParameters streamParameters(PaDeviceIndex d, bool input, double suggested_ms) {
  const PaDeviceInfo* info = Pa_GetDeviceInfo(d);
  PaStreamParameters p{};
  p.device = d;
  p.channelCount = kChannels;
  p.sampleFormat = paFloat32;
  p.suggestedLatency = suggested_ms > 0
                           ? suggested_ms / 1e3
                           : (input ? info->defaultLowInputLatency : info->defaultLowOutputLatency);
  p.hostApiSpecificStreamInfo = nullptr;
  return p;
}

core::Result<StreamPtr> openStream(const AudioConfig& c, const PaStreamParameters* in,
                                   const PaStreamParameters* out, PaStreamCallback* cb,
                                   void* user) {
  const PaError supported = Pa_IsFormatSupported(in, out, c.sample_rate_hz);
  if (supported != paFormatIsSupported) {
    const PaDeviceIndex d = in ? in->device : out->device;
    return core::Error{"audio.sample_rate_hz = " + std::to_string(c.sample_rate_hz) +
                       ": stereo float32 is not supported by " + describeDevice(d) + ": " +
                       paError(supported)};
  }
  PaStream* s = nullptr;
  const unsigned long fpb = c.frames_per_buffer > 0
                                ? static_cast<unsigned long>(c.frames_per_buffer)
                                : paFramesPerBufferUnspecified;
  const PaError e = Pa_OpenStream(&s, in, out, c.sample_rate_hz, fpb, paNoFlag, cb, user);
  if (e != paNoError)
    return core::Error{"cannot open audio stream on " +
                       describeDevice(in ? in->device : out->device) + ": " + paError(e)};
  return StreamPtr(s);
}

core::Status startStream(PaStream* s, const std::string& what) {
  const PaError e = Pa_StartStream(s);
  if (e != paNoError) return core::Error{"cannot start " + what + ": " + paError(e)};
  return {};
}

}  // namespace periscope::audio::pa
