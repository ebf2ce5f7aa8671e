// audio/jack/jack_patch.cpp — libjack client that lists and connects ports.
#include "audio/jack_patch.h"

#include <jack/jack.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

namespace periscope::audio {

struct JackPatchbay::Impl {
  jack_client_t* client = nullptr;
  ~Impl() {
    if (client) jack_client_close(client);
  }
};

JackPatchbay::JackPatchbay(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
JackPatchbay::~JackPatchbay() = default;

core::Result<std::unique_ptr<JackPatchbay>> JackPatchbay::open(const std::string& client_name) {
  auto impl = std::make_unique<Impl>();
  jack_status_t status{};
  impl->client = jack_client_open(client_name.c_str(), JackNoStartServer, &status);
  if (!impl->client) {
    const char* server = std::getenv("JACK_DEFAULT_SERVER");
    return core::Error{"cannot connect to JACK server '" +
                       std::string(server ? server : "default") + "' (status 0x" +
                       std::to_string(static_cast<unsigned>(status)) + "): is jackd running?"};
  }
  return std::unique_ptr<JackPatchbay>(new JackPatchbay(std::move(impl)));
}

std::vector<std::string> JackPatchbay::ports(const std::string& regex) const {
  std::vector<std::string> out;
  const char** names = jack_get_ports(impl_->client, regex.c_str(), nullptr, 0);
  for (int i = 0; names && names[i]; ++i) out.emplace_back(names[i]);
  if (names) jack_free(names);
  return out;
}

core::Status JackPatchbay::connect(const std::string& a, const std::string& b) {
  const int r = jack_connect(impl_->client, a.c_str(), b.c_str());
  if (r != 0 && r != EEXIST)
    return core::Error{"JACK: cannot connect " + a + " -> " + b + " (" + std::to_string(r) + ")"};
  return {};
}

core::Status JackPatchbay::disconnect(const std::string& a, const std::string& b) {
  if (jack_disconnect(impl_->client, a.c_str(), b.c_str()) != 0)
    return core::Error{"JACK: cannot disconnect " + a + " -> " + b};
  return {};
}

core::Status JackPatchbay::loopPortAudioClient(const std::string& prefix) {
  const auto outs = ports("^" + prefix + "[^:]*:out_");
  const auto ins = ports("^" + prefix + "[^:]*:in_");
  if (outs.empty() || ins.empty() || outs.size() != ins.size())
    return core::Error{"JACK: no PortAudio client '" + prefix + "' with matching in_/out_ ports"};
  for (const auto& in : ins) {
    jack_port_t* port = jack_port_by_name(impl_->client, in.c_str());
    const char** sources = port ? jack_port_get_all_connections(impl_->client, port) : nullptr;
    for (int i = 0; sources && sources[i]; ++i) (void)disconnect(sources[i], in);
    if (sources) jack_free(sources);
  }
  for (std::size_t i = 0; i < outs.size(); ++i)
    if (auto st = connect(outs[i], ins[i]); !st) return st;
  return {};
}

}  // namespace periscope::audio
