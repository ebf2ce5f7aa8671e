// audio/portaudio/round_trip.cpp — play the chirp on a duplex stream, record, correlate.
#include "audio/round_trip.h"

#include <atomic>
#include <cmath>
#include <thread>
#include <vector>

#include "audio/chain.h"
#include "audio/portaudio/pa_common.h"

namespace periscope::audio {

namespace {

// Shared between the control thread and the callback; every buffer is sized before start.
struct Measurement {
  std::vector<float> ref_left, ref_right;
  std::vector<float> recording;  // interleaved, starts with the first played frame
  std::size_t played = 0, recorded = 0;
  std::atomic<bool> armed{false};
  std::atomic<bool> done{false};
  std::atomic<int> frames_per_callback{0};

  static int callback(const void* in, void* out, unsigned long frames,
                      const PaStreamCallbackTimeInfo*, PaStreamCallbackFlags, void* user) {
    auto* m = static_cast<Measurement*>(user);
    auto* o = static_cast<float*>(out);
    const auto* i = static_cast<const float*>(in);
    m->frames_per_callback.store(static_cast<int>(frames), std::memory_order_relaxed);
    const bool armed = m->armed.load(std::memory_order_acquire);
    const std::size_t capacity = m->recording.size() / kChannels;
    for (unsigned long f = 0; f < frames; ++f) {
      float l = 0.0f, r = 0.0f;
      if (armed && m->played < m->ref_left.size()) {
        l = m->ref_left[m->played];
        r = m->ref_right[m->played];
      }
      if (armed) ++m->played;
      o[2 * f] = l;
      o[2 * f + 1] = r;
      if (armed && m->recorded < capacity) {
        m->recording[2 * m->recorded] = i ? i[2 * f] : 0.0f;
        m->recording[2 * m->recorded + 1] = i ? i[2 * f + 1] : 0.0f;
        ++m->recorded;
      }
    }
    if (armed && m->recorded >= capacity) m->done.store(true, std::memory_order_release);
    return paContinue;
  }
};

std::vector<float> channel(const std::vector<float>& interleaved, int c) {
  std::vector<float> out(interleaved.size() / kChannels);
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = interleaved[kChannels * i + c];
  return out;
}

}  // namespace

core::Result<RoundTripReport> measureRoundTrip(const AudioConfig& c,
                                               const RoundTripOptions& options) {
  auto devices = pa::openConfiguredDevices(c, kChannels);
  if (!devices) return devices.error();
  const PaDeviceIndex in = devices->input, out = devices->output;
  if (in != out)
    return core::Error{
        "latency measurement needs input and output on one device (one duplex "
        "stream counts the delay exactly); audio.input_device is " +
        pa::describeDevice(in) + ", audio.output_device " + pa::describeDevice(out)};

  TestSignalSettings sig;
  sig.sample_rate_hz = c.sample_rate_hz;
  Measurement m;
  m.ref_left = testSignal(sig, 0);
  m.ref_right = testSignal(sig, 1);
  const auto max_lag = static_cast<std::size_t>(options.max_delay_ms * 1e-3 * c.sample_rate_hz);
  m.recording.assign((m.ref_left.size() + max_lag) * kChannels, 0.0f);

  const PaDeviceInfo* info = Pa_GetDeviceInfo(in);
  PaStreamParameters ip{
      in, kChannels, paFloat32,
      c.target_latency_ms > 0 ? c.target_latency_ms / 1e3 : info->defaultLowInputLatency, nullptr};
  PaStreamParameters op{
      out, kChannels, paFloat32,
      c.target_latency_ms > 0 ? c.target_latency_ms / 1e3 : info->defaultLowOutputLatency, nullptr};
  PaStream* raw = nullptr;
  const unsigned long fpb = c.frames_per_buffer > 0
                                ? static_cast<unsigned long>(c.frames_per_buffer)
                                : paFramesPerBufferUnspecified;
  PaError e =
      Pa_OpenStream(&raw, &ip, &op, c.sample_rate_hz, fpb, paNoFlag, &Measurement::callback, &m);
  if (e != paNoError)
    return core::Error{"cannot open duplex stream on " + pa::describeDevice(in) + ": " +
                       pa::paError(e)};
  std::unique_ptr<PaStream, void (*)(PaStream*)> stream(raw, [](PaStream* s) {
    Pa_AbortStream(s);
    Pa_CloseStream(s);
  });
  if ((e = Pa_StartStream(raw)) != paNoError)
    return core::Error{"cannot start duplex stream: " + pa::paError(e)};
  if (options.after_start) {
    if (auto st = options.after_start(); !st) return st.error();
  }
  m.armed.store(true, std::memory_order_release);
  // Real time plus generous slack for a loaded machine; a stalled stream is an error.
  const double expected_s = static_cast<double>(m.recording.size() / kChannels) / c.sample_rate_hz;
  const auto deadline = core::Clock::nowNs() + core::sToNs(expected_s * 4 + 5.0);
  while (!m.done.load(std::memory_order_acquire)) {
    if (core::Clock::nowNs() > deadline)
      return core::Error{"latency measurement: the stream on " + pa::describeDevice(in) +
                         " stopped delivering audio"};
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  stream.reset();  // the callback is finished with `m` from here on

  RoundTripReport report;
  report.sample_rate_hz = c.sample_rate_hz;
  report.frames_per_callback = m.frames_per_callback.load();
  const auto rec_left = channel(m.recording, 0);
  const auto rec_right = channel(m.recording, 1);
  report.left = estimateDelay(m.ref_left, rec_left, max_lag, c.sample_rate_hz);
  report.right = estimateDelay(m.ref_right, rec_right, max_lag, c.sample_rate_hz);
  report.left_in_right = estimateDelay(m.ref_left, rec_right, max_lag, c.sample_rate_hz);
  if (!report.left.found || !report.right.found)
    return core::Error{"latency measurement: the test signal did not come back (peak " +
                       std::to_string(report.left.peak) + " left, " +
                       std::to_string(report.right.peak) +
                       " right); is the output looped back to the input?"};
  return report;
}

}  // namespace periscope::audio
