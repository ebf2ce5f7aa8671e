// renderer/openxr/xr_swapchain.h — the display's swapchains: the image format, one swapchain
// with a GL framebuffer per image, and reading an image back.
#pragma once

#include <cstdint>
#include <vector>

#include "core/result.h"
#include "renderer/image.h"
#include "renderer/openxr/xr_handles.h"
#include "renderer/xr_display.h"

namespace periscope::renderer {

// The camera image is sRGB-encoded: an sRGB swapchain takes its bytes as they are.
core::Result<std::int64_t> swapchainFormat(XrSession session);
// One swapchain and a framebuffer for each of its images.
core::Status makeSwapchain(XrSession session, std::int64_t format, int w, int hgt, const char* what,
                           const XrGlContext& gl, XrSwapchain& chain,
                           std::vector<XrSwapchainImageOpenGLKHR>& images,
                           std::vector<GLuint>& fbos);
// A w x h block of `fbo` from (x0, 0), flipped to row 0 at the top.
void readBack(GLuint fbo, int x0, int w, int hgt, std::vector<std::uint8_t>& rows, RgbImage& out);

}  // namespace periscope::renderer
