// app/src/cmd_audio.cpp — `periscope audio`: list devices, measure latency, offline WAV, live
// passthrough.
#include <spdlog/spdlog.h>

#include <iostream>
#include <memory>
#include <optional>

#include "app/src/commands.h"
#include "audio/audio_reports.h"
#include "audio/audio_telemetry.h"
#include "audio/devices.h"
#include "core/run_folder.h"
#include "core/telemetry.h"

namespace periscope::app {

namespace {

struct AudioOptions {
  bool list = false;
  bool measure_latency = false;
  bool jack_loopback = false;
  std::string in_wav, out_wav;
  double seconds = 0.0;  // live passthrough; 0: until SIGINT/SIGTERM
};

int listDevices(const audio::AudioConfig& c) {
  auto devices = audio::listDevices(c.host_api, c.jack_client_name);
  if (!devices) {
    spdlog::error("{}", devices.error().message);
    return 1;
  }
  std::cout << audio::formatDeviceTable(*devices);
  return 0;
}

// Prints the round trip; returns it (ms), or nothing after logging the error.
std::optional<double> measureLatency(const audio::AudioConfig& c, bool jack_loopback) {
  auto r = audio::measureRoundTripLooped(c, jack_loopback);
  if (!r) {
    spdlog::error("{}", r.error().message);
    return std::nullopt;
  }
  std::cout << audio::formatRoundTrip(*r) << std::flush;
  return r->delayMs();
}

int offline(const audio::AudioConfig& c, const AudioOptions& o) {
  auto r = audio::processWavFile(o.in_wav, o.out_wav, c.chainSettings());
  if (!r) {
    spdlog::error("{}", r.error().message);
    return 1;
  }
  std::cout << audio::formatWavProcess(*r, o.out_wav) << "\n";
  return 0;
}

// `measured_ms`: a round trip measured just before, recorded in audio.csv.
int live(const LoadedConfig& cfg, const AudioOptions& o, std::optional<double> measured_ms) {
  if (!cfg.config.audio.enabled) {
    spdlog::error("audio.enabled = false: nothing to pass through");
    return 1;
  }
  std::unique_ptr<core::TelemetryWriter> writer;
  core::TelemetryStream* stream = nullptr;
  if (cfg.config.telemetry.enabled) {
    auto folder = core::prepareRunFolder(cfg.config.telemetry);
    if (!folder) {
      spdlog::error("{}", folder.error().message);
      return 1;
    }
    if (!folder->warning.empty()) spdlog::warn("telemetry: {}", folder->warning);
    spdlog::info("telemetry: writing to {}", folder->describe());
    auto w = core::TelemetryWriter::open(folder->directory, cfg.config.telemetry.options());
    if (!w) {
      spdlog::error("{}", w.error().message);
      return 1;
    }
    writer = std::move(*w);
    auto s = writer->addStream<audio::AudioStatusRecord>("audio");
    if (!s) {
      spdlog::error("{}", s.error().message);
      return 1;
    }
    stream = *s;
  }
  audio::AudioSupervisor supervisor(cfg.config.audio, stream);
  if (measured_ms) supervisor.setMeasuredLatencyMs(*measured_ms);
  audio::watchPassthrough(supervisor, o.seconds, std::cout,
                          [](const std::string& line) { spdlog::info("{}", line); });
  return 0;
}

}  // namespace

void addAudioCommand(CLI::App& app, CommandContext& ctx) {
  auto* cmd = app.add_subcommand(
      "audio", "Stereo microphone passthrough: list devices, measure latency, offline WAV, live");
  auto o = std::make_shared<AudioOptions>();
  cmd->add_flag("--list", o->list, "List PortAudio devices of audio.host_api");
  cmd->add_flag("--measure-latency", o->measure_latency,
                "Play a chirp, record it back through a loopback, report the round trip; with "
                "--seconds, then run the passthrough and record the measurement in audio.csv");
  cmd->add_flag("--jack-loopback", o->jack_loopback,
                "With --measure-latency: connect the JACK output ports to the input ports");
  auto* in = cmd->add_option("--in", o->in_wav, "Offline: input WAV")->check(CLI::ExistingFile);
  auto* out = cmd->add_option("--out", o->out_wav, "Offline: output WAV (32-bit float)");
  in->needs(out);
  out->needs(in);
  cmd->add_option("--seconds", o->seconds, "Live passthrough for this long (0: until Ctrl-C)")
      ->check(CLI::NonNegativeNumber);
  cmd->callback([&ctx, o] {
    auto loaded = ctx.loadConfig();
    if (!loaded) return;
    const audio::AudioConfig& c = loaded->config.audio;
    if (o->list) {
      ctx.exit_code = listDevices(c);
    } else if (o->measure_latency) {
      const auto measured = measureLatency(c, o->jack_loopback);
      ctx.exit_code = !measured ? 1 : o->seconds > 0 ? live(*loaded, *o, measured) : 0;
    } else if (!o->in_wav.empty()) {
      ctx.exit_code = offline(c, *o);
    } else {
      ctx.exit_code = live(*loaded, *o, std::nullopt);
    }
  });
}

}  // namespace periscope::app
