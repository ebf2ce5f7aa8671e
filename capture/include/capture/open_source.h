// capture/open_source.h — capture's own sources the [camera] section names, built by their
// backend factories.
#pragma once

#include <memory>

#include "capture/capture_config.h"
#include "core/result.h"
#include "core/stereo_source.h"

namespace periscope::capture {

// The uvc, pair, file and synthetic sources. Errors name the key that is wrong
// (camera.file.path empty, ...); network and virtual are refused: they belong to other parts,
// and app/'s camera registry (app/src/camera_registry.h) opens every source.
core::Result<std::unique_ptr<core::StereoSource>> openSource(const CaptureConfig& config);

}  // namespace periscope::capture
