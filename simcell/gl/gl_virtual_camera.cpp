// simcell/gl/gl_virtual_camera.cpp — the scene as shader constants, ray textures, draw, read
// back.
#include "simcell/gl_virtual_camera.h"

#include <GL/glew.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>

#include "simcell/virtual_camera.h"
#include "renderer/gl_program.h"
#include "renderer/shader_library.h"

namespace periscope::simcell {
namespace {

std::string num(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.9g", v);
  std::string s = text;
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";  // a GLSL float literal
  return s;
}

std::string vec3Text(const Eigen::Vector3d& v) {
  return "vec3(" + num(v.x()) + ", " + num(v.y()) + ", " + num(v.z()) + ")";
}
std::string vec3Text(const Rgb& c) {
  return "vec3(" + num(c.r) + ", " + num(c.g) + ", " + num(c.b) + ")";
}

// `const T NAME[n] = T[n](...)`, with one dummy element when the list is empty (GLSL has no
// zero-length arrays; the loops run to the real count).
template <typename Item, typename Fn>
std::string constArray(const char* type, const char* name, const std::vector<Item>& items,
                       const std::string& dummy, Fn text) {
  const std::size_t n = std::max<std::size_t>(items.size(), 1);
  std::string s = std::string("const ") + type + " " + name + "[" + std::to_string(n) +
                  "] = " + type + "[" + std::to_string(n) + "](";
  if (items.empty()) s += dummy;
  for (std::size_t i = 0; i < items.size(); ++i) s += (i ? ", " : "") + text(items[i]);
  return s + ");\n";
}

}  // namespace

std::string sceneGlsl(const Scene& scene, std::vector<std::uint8_t>& glyph_mask,
                      int& glyph_mask_w_px) {
  std::string s;
  s += "const float FLOOR_TILE_MM = " + num(scene.floor_tile_mm) + ";\n";
  s += "const float FLOOR_HALF_MM = " + num(scene.floor_half_size_mm) + ";\n";
  s += "const int N_SPHERES = " + std::to_string(scene.spheres.size()) + ";\n";
  s += constArray("vec4", "SPHERE", scene.spheres, "vec4(0.0)", [](const Sphere& p) {
    return "vec4(" + num(p.centre_mm.x()) + ", " + num(p.centre_mm.y()) + ", " +
           num(p.centre_mm.z()) + ", " + num(p.radius_mm) + ")";
  });
  s += constArray("vec3", "SPHERE_COLOUR", scene.spheres, "vec3(0.0)",
                  [](const Sphere& p) { return vec3Text(p.colour); });
  std::vector<Box> boxes;
  std::vector<int> first, end;
  for (const BoxGroup& g : scene.box_groups) {
    first.push_back(static_cast<int>(boxes.size()));
    boxes.insert(boxes.end(), g.boxes.begin(), g.boxes.end());
    end.push_back(static_cast<int>(boxes.size()));
  }
  s += "const int N_GROUPS = " + std::to_string(scene.box_groups.size()) + ";\n";
  s += constArray("vec3", "GROUP_MIN", scene.box_groups, "vec3(0.0)",
                  [](const BoxGroup& g) { return vec3Text(g.min_mm); });
  s += constArray("vec3", "GROUP_MAX", scene.box_groups, "vec3(0.0)",
                  [](const BoxGroup& g) { return vec3Text(g.max_mm); });
  s += constArray("int", "GROUP_FIRST", first, "0", [](int i) { return std::to_string(i); });
  s += constArray("int", "GROUP_END", end, "0", [](int i) { return std::to_string(i); });
  // Every test as straight-line code with constant indices (no loop, no run-time index).
  s += "#define CELL_SPHERE_TESTS";
  for (std::size_t i = 0; i < scene.spheres.size(); ++i)
    s += " sphereTest(" + std::to_string(i) + ", o, d, best, hit, colour, normal);";
  s += "\n#define CELL_SIGN_TESTS";
  for (std::size_t i = 0; i < scene.signs.size(); ++i)
    s += " signTest(" + std::to_string(i) +
         ", o, d, best, hit, normal, on_sign, maybe_ink, ink_texel, sign_background, sign_ink);";
  s += "\n";
  s += "#define CELL_BOX_TESTS";
  for (std::size_t g = 0; g < scene.box_groups.size(); ++g) {
    s += " if (groupTest(" + std::to_string(g) + ", o, inv, best)) {";
    for (int i = first[g]; i < end[g]; ++i)
      s += " boxTest(" + std::to_string(i) + ", o, inv, d, best, hit, colour, normal);";
    s += " }";
  }
  s += "\n";
  s += constArray("vec3", "BOX_MIN", boxes, "vec3(0.0)",
                  [](const Box& b) { return vec3Text(b.min_mm); });
  s += constArray("vec3", "BOX_MAX", boxes, "vec3(0.0)",
                  [](const Box& b) { return vec3Text(b.max_mm); });
  s += constArray("vec3", "BOX_COLOUR", boxes, "vec3(0.0)",
                  [](const Box& b) { return vec3Text(b.colour); });
  s += "const int N_SIGNS = " + std::to_string(scene.signs.size()) + ";\n";
  s += constArray("vec3", "SIGN_CENTRE", scene.signs, "vec3(0.0)",
                  [](const Sign& g) { return vec3Text(g.centre_mm); });
  s += constArray("vec3", "SIGN_RIGHT", scene.signs, "vec3(0.0)",
                  [](const Sign& g) { return vec3Text(g.right); });
  s += constArray("vec3", "SIGN_UP", scene.signs, "vec3(0.0)",
                  [](const Sign& g) { return vec3Text(g.up); });
  s += constArray("vec2", "SIGN_SIZE", scene.signs, "vec2(1.0)", [](const Sign& g) {
    return "vec2(" + num(g.width_mm) + ", " + num(g.height_mm) + ")";
  });
  s += constArray("vec3", "SIGN_BACKGROUND", scene.signs, "vec3(0.0)",
                  [](const Sign& g) { return vec3Text(g.background); });
  s += constArray("vec3", "SIGN_INK", scene.signs, "vec3(0.0)",
                  [](const Sign& g) { return vec3Text(g.ink); });
  s += constArray("int", "SIGN_CHARS", scene.signs, "1", [](const Sign& g) {
    return std::to_string(std::max<std::size_t>(g.text.size(), 1));
  });

  // Glyph ink per sign: column 6 * char + glyph column (the sixth is the gap), 7 rows each.
  std::size_t longest = 1;
  for (const Sign& g : scene.signs) longest = std::max(longest, g.text.size());
  glyph_mask_w_px = static_cast<int>(6 * longest);
  const std::size_t rows = 7 * std::max<std::size_t>(scene.signs.size(), 1);
  glyph_mask.assign(static_cast<std::size_t>(glyph_mask_w_px) * rows, 0);
  for (std::size_t si = 0; si < scene.signs.size(); ++si) {
    const std::string& text = scene.signs[si].text;
    for (std::size_t ch = 0; ch < text.size(); ++ch) {
      const unsigned char* glyph = glyph5x7(text[ch]);
      if (!glyph) continue;
      for (int row = 0; row < 7; ++row)
        for (int cx = 0; cx < 5; ++cx)
          if ((glyph[row] >> (4 - cx)) & 1)
            glyph_mask[(7 * si + static_cast<std::size_t>(row)) *
                           static_cast<std::size_t>(glyph_mask_w_px) +
                       6 * ch + static_cast<std::size_t>(cx)] = 255;
    }
  }
  return s;
}

struct GlVirtualCamera::Gl {
  std::optional<renderer::GlProgram> program;
  GLuint vao = 0, rays_tex = 0, glyph_tex = 0, color_tex = 0, fbo = 0;
  GLint loc_R = -1, loc_origin = -1;
  ~Gl() {
    if (fbo) glDeleteFramebuffers(1, &fbo);
    const GLuint textures[] = {rays_tex, glyph_tex, color_tex};
    for (GLuint t : textures)
      if (t) glDeleteTextures(1, &t);
    if (vao) glDeleteVertexArrays(1, &vao);
  }
};

GlVirtualCamera::~GlVirtualCamera() = default;

core::Result<std::unique_ptr<GlVirtualCamera>> GlVirtualCamera::create(
    const core::StereoCalibration& calibration, const Scene& scene,
    const std::filesystem::path& shader_dir) {
  auto vert = renderer::loadShaderSource("fullscreen.vert", shader_dir);
  if (!vert) return vert.error();
  auto frag = renderer::loadShaderSource("sim_cell.frag", shader_dir);
  if (!frag) return frag.error();
  std::vector<std::uint8_t> glyph_mask;
  int glyph_w = 0;
  const std::string constants = sceneGlsl(scene, glyph_mask, glyph_w);
  const std::size_t end_of_version = frag->text.find('\n');
  if (end_of_version == std::string::npos)
    return core::Error{"shader sim_cell.frag (" + frag->origin + ") has no #version line"};
  // `#line 2` keeps the driver's line numbers those of the file.
  frag->text.insert(end_of_version + 1, constants + "#line 2\n");
  auto program = renderer::GlProgram::build(*vert, *frag);
  if (!program) return program.error();

  std::unique_ptr<GlVirtualCamera> cam(new GlVirtualCamera());  // private constructor
  cam->width_px_ = calibration.left.intrinsics.width_px;
  cam->height_px_ = calibration.left.intrinsics.height_px;
  cam->baseline_mm_ = std::abs(calibration.right_from_left_mm.x());
  cam->R_cam_eye_[0] = calibration.left.R_rect_cam.transpose();
  cam->R_cam_eye_[1] = calibration.right.R_rect_cam.transpose();
  cam->gl_ = std::make_unique<Gl>();
  Gl& gl = *cam->gl_;
  gl.program.emplace(std::move(*program));
  const int w = cam->width_px_, h = cam->height_px_;

  // Both eyes' rays side by side, row 0 = image row 0 (the target is read back the same way up).
  const std::vector<Eigen::Vector3f> rays[2] = {pixelRays(calibration.left.intrinsics, w, h),
                                                pixelRays(calibration.right.intrinsics, w, h)};
  std::vector<float> texels(static_cast<std::size_t>(2 * w) * h * 3);
  for (int y = 0; y < h; ++y)
    for (int e = 0; e < 2; ++e)
      for (int x = 0; x < w; ++x) {
        const Eigen::Vector3f& r = rays[e][static_cast<std::size_t>(y) * w + x];
        float* t = &texels[(static_cast<std::size_t>(y) * 2 * w + e * w + x) * 3];
        t[0] = r.x(), t[1] = r.y(), t[2] = r.z();
      }
  glGenVertexArrays(1, &gl.vao);
  glBindBuffer(GL_PIXEL_UNPACK_BUFFER, 0);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  auto texture = [](GLint internal, int tw, int th, GLenum format, GLenum type, const void* data) {
    GLuint t = 0;
    glGenTextures(1, &t);
    glBindTexture(GL_TEXTURE_2D, t);
    glTexImage2D(GL_TEXTURE_2D, 0, internal, tw, th, 0, format, type, data);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    return t;
  };
  gl.rays_tex = texture(GL_RGB32F, 2 * w, h, GL_RGB, GL_FLOAT, texels.data());
  gl.glyph_tex = texture(GL_R8, glyph_w, static_cast<int>(glyph_mask.size()) / glyph_w, GL_RED,
                         GL_UNSIGNED_BYTE, glyph_mask.data());
  gl.color_tex = texture(GL_RGBA8, 2 * w, h, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
  glGenFramebuffers(1, &gl.fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, gl.fbo);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, gl.color_tex, 0);
  const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  if (status != GL_FRAMEBUFFER_COMPLETE)
    return core::Error{"simulated cell framebuffer " + std::to_string(2 * w) + "x" +
                       std::to_string(h) + " incomplete"};
  glUseProgram(gl.program->id());
  glUniform1i(gl.program->uniform("u_rays"), 0);
  glUniform1i(gl.program->uniform("u_glyphs"), 1);
  gl.loc_R = gl.program->uniform("u_R_base_ray");
  gl.loc_origin = gl.program->uniform("u_origin_mm");
  glUseProgram(0);
  if (const GLenum e = glGetError(); e != GL_NO_ERROR) {
    char code[16];
    std::snprintf(code, sizeof code, "0x%04x", static_cast<unsigned>(e));
    return core::Error{std::string("GL error ") + code + " while creating the simulated cell"};
  }
  return cam;
}

void GlVirtualCamera::render(const Eigen::Isometry3d& T_base_cam, core::StereoFrame& out) {
  out.resize(2 * width_px_, height_px_, core::PixelFormat::kBgr8);
  Gl& gl = *gl_;
  glBindFramebuffer(GL_FRAMEBUFFER, gl.fbo);
  glDisable(GL_BLEND);
  glDisable(GL_DEPTH_TEST);
  glBindVertexArray(gl.vao);
  glUseProgram(gl.program->id());
  glActiveTexture(GL_TEXTURE1);
  glBindTexture(GL_TEXTURE_2D, gl.glyph_tex);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, gl.rays_tex);
  for (int e = 0; e < 2; ++e) {
    // As VirtualCamera::renderRows: each eye at -/+ baseline/2 along the rig's x.
    const Eigen::Vector3d eye_offset(e == 0 ? -0.5 * baseline_mm_ : 0.5 * baseline_mm_, 0, 0);
    const Eigen::Vector3f origin = (T_base_cam * eye_offset).cast<float>();
    const Eigen::Matrix3f R = (T_base_cam.linear() * R_cam_eye_[e]).cast<float>();
    glUniformMatrix3fv(gl.loc_R, 1, GL_FALSE, R.data());  // Eigen is column-major, as GL
    glUniform3f(gl.loc_origin, origin.x(), origin.y(), origin.z());
    glViewport(e * width_px_, 0, width_px_, height_px_);
    glDrawArrays(GL_TRIANGLES, 0, 3);
  }
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, 2 * width_px_, height_px_, GL_BGR, GL_UNSIGNED_BYTE, out.pixels.data());
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

}  // namespace periscope::simcell
