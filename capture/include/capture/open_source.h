// capture/open_source.h — the source the [camera] section names, built by its backend factory.
#pragma once

#include <memory>

#include "capture/capture_config.h"
#include "core/result.h"
#include "core/stereo_source.h"

namespace periscope::capture {

// Errors name the key that is wrong (camera.file.path empty, ...). Sources the app adds itself
// (the simulated cell's virtual camera) are not built here.
core::Result<std::unique_ptr<core::StereoSource>> openSource(const CaptureConfig& config);

}  // namespace periscope::capture
