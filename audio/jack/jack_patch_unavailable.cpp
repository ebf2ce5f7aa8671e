// audio/jack/jack_patch_unavailable.cpp — the JACK patchbay in a build without libjack.
//
// open() always fails, so no JackPatchbay exists and the other members are never reached;
// they still answer honestly.
#include "audio/jack_patch.h"

namespace periscope::audio {

namespace {
const char* const kNoJack =
    "JACK: this build of Periscope has no JACK support (configured with "
    "PERISCOPE_WITH_JACK=OFF); rebuild with libjack-jackd2-dev installed";
}

struct JackPatchbay::Impl {};

JackPatchbay::JackPatchbay(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
JackPatchbay::~JackPatchbay() = default;

core::Result<std::unique_ptr<JackPatchbay>> JackPatchbay::open(const std::string& /*name*/) {
  return core::Error{kNoJack};
}

std::vector<std::string> JackPatchbay::ports(const std::string& /*regex*/) const {
  return {};
}

core::Status JackPatchbay::connect(const std::string& /*source*/, const std::string& /*dest*/) {
  return core::Error{kNoJack};
}

core::Status JackPatchbay::disconnect(const std::string& /*source*/, const std::string& /*dest*/) {
  return core::Error{kNoJack};
}

core::Status JackPatchbay::loopPortAudioClient(const std::string& /*prefix*/) {
  return core::Error{kNoJack};
}

}  // namespace periscope::audio
