// tests/test_build_features.cpp — the optional parts (PERISCOPE_WITH_JACK, _OPENHMD): built in,
// they work; left out, asking for them says that this build lacks them and how to get them.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "audio/jack_patch.h"
#include "renderer/renderer_config.h"
#include "tracking/pose_source.h"

namespace periscope {
namespace {

bool saysBuildLacks(const std::string& message, const std::string& option) {
  return message.find("this build of Periscope has no") != std::string::npos &&
         message.find(option + "=OFF") != std::string::npos;
}

TEST(BuildFeatures, JackPatchbay) {
  setenv("JACK_DEFAULT_SERVER", "periscope_test_absent_server", 1);  // never one to join
  auto patch = audio::JackPatchbay::open("periscope_features");
  ASSERT_FALSE(patch.ok());
  EXPECT_EQ(saysBuildLacks(patch.error().message, "PERISCOPE_WITH_JACK"), !PERISCOPE_WITH_JACK)
      << patch.error().message;
}

TEST(BuildFeatures, OpenHmdPoseSource) {
  auto src = tracking::openOpenHmdPoseSource(0, "HMD Null Device");
  if (PERISCOPE_WITH_OPENHMD) {
    EXPECT_TRUE(src.ok()) << src.error().message;
  } else {
    ASSERT_FALSE(src.ok());
    EXPECT_TRUE(saysBuildLacks(src.error().message, "PERISCOPE_WITH_OPENHMD"))
        << src.error().message;
  }
}

TEST(BuildFeatures, OpenHmdLensProfile) {
  auto profile = renderer::openHmdProfile(0);
  if (PERISCOPE_WITH_OPENHMD) {
    EXPECT_TRUE(profile.ok()) << profile.error().message;
  } else {
    ASSERT_FALSE(profile.ok());
    EXPECT_TRUE(saysBuildLacks(profile.error().message, "PERISCOPE_WITH_OPENHMD"))
        << profile.error().message;
  }
}

}  // namespace
}  // namespace periscope
