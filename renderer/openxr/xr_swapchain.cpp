// renderer/openxr/xr_swapchain.cpp — swapchain images as GL framebuffers, and read back.
#include "renderer/openxr/xr_swapchain.h"

#include <algorithm>
#include <cstring>
#include <string>

#include "renderer/openxr/xr_result.h"

namespace periscope::renderer {

// The camera image is sRGB-encoded: an sRGB swapchain takes its bytes as they are.
core::Result<std::int64_t> swapchainFormat(XrSession session) {
  std::uint32_t n_formats = 0;
  xrEnumerateSwapchainFormats(session, 0, &n_formats, nullptr);
  std::vector<std::int64_t> formats(n_formats);
  xrEnumerateSwapchainFormats(session, n_formats, &n_formats, formats.data());
  for (std::int64_t want : {std::int64_t{GL_SRGB8_ALPHA8}, std::int64_t{GL_RGBA8}}) {
    if (std::find(formats.begin(), formats.end(), want) != formats.end()) return want;
  }
  return core::Error{"OpenXR runtime offers neither GL_SRGB8_ALPHA8 nor GL_RGBA8"};
}

// One swapchain and a framebuffer for each of its images.
core::Status makeSwapchain(XrSession session, std::int64_t format, int w, int hgt, const char* what,
                           const XrGlContext& gl, XrSwapchain& chain,
                           std::vector<XrSwapchainImageOpenGLKHR>& images,
                           std::vector<GLuint>& fbos) {
  auto swci = xrStruct<XrSwapchainCreateInfo>(XR_TYPE_SWAPCHAIN_CREATE_INFO);
  swci.usageFlags = XR_SWAPCHAIN_USAGE_COLOR_ATTACHMENT_BIT | XR_SWAPCHAIN_USAGE_SAMPLED_BIT;
  swci.format = format;
  swci.sampleCount = 1;
  swci.width = static_cast<std::uint32_t>(w);
  swci.height = static_cast<std::uint32_t>(hgt);
  swci.faceCount = 1;
  swci.arraySize = 1;
  swci.mipCount = 1;
  if (XrResult r = xrCreateSwapchain(session, &swci, &chain); XR_FAILED(r))
    return core::Error{xrCallError((std::string("xrCreateSwapchain(") + what + ")").c_str(), r)};
  std::uint32_t n_images = 0;
  xrEnumerateSwapchainImages(chain, 0, &n_images, nullptr);
  images.assign(n_images, {XR_TYPE_SWAPCHAIN_IMAGE_OPENGL_KHR, nullptr, 0});
  if (XrResult r = xrEnumerateSwapchainImages(
          chain, n_images, &n_images, reinterpret_cast<XrSwapchainImageBaseHeader*>(images.data()));
      XR_FAILED(r))
    return core::Error{xrCallError("xrEnumerateSwapchainImages", r)};
  gl.make_current();
  fbos.assign(n_images, 0);
  glGenFramebuffers(static_cast<GLsizei>(n_images), fbos.data());
  for (std::uint32_t i = 0; i < n_images; ++i) {
    glBindFramebuffer(GL_FRAMEBUFFER, fbos[i]);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, images[i].image, 0);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      return core::Error{std::string("OpenXR ") + what + " swapchain image " + std::to_string(i) +
                         " is not a complete GL framebuffer"};
  }
  return {};
}

// A w x h block of `fbo` from (x0, 0), flipped to row 0 at the top.
void readBack(GLuint fbo, int x0, int w, int hgt, std::vector<std::uint8_t>& rows, RgbImage& out) {
  rows.resize(static_cast<std::size_t>(w) * static_cast<std::size_t>(hgt) * 4);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(x0, 0, w, hgt, GL_RGBA, GL_UNSIGNED_BYTE, rows.data());
  out.resize(w, hgt);
  for (int y = 0; y < hgt; ++y) {
    const std::uint8_t* src = rows.data() + static_cast<std::size_t>(hgt - 1 - y) * w * 4;
    for (int x = 0; x < w; ++x) std::memcpy(out.at(x, y), src + x * 4, 3);
  }
}

}  // namespace periscope::renderer
