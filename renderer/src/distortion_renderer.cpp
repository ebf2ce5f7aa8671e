// renderer/src/distortion_renderer.cpp — PBO upload, optional YUYV conversion, the distortion pass.
#include "renderer/distortion_renderer.h"

#include <GL/glew.h>

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstring>
#include <string>

#include "renderer/gl_program.h"

namespace periscope::renderer {

GpuRendererOptions gpuRendererOptions(const RendererConfig& r) {
  GpuRendererOptions ro;
  ro.shader_dir = r.shader_dir;
  ro.pbo_count = r.pbo_count;
  ro.lens_table = r.lens_table;
  ro.mesh_cell_px = r.mesh_cell_px;
  return ro;
}

namespace {

struct UploadFormat {
  GLint internal_format;
  GLenum format;
  int texture_w_divisor;  // YUYV: one RGBA texel per two pixels
};

UploadFormat uploadFormat(core::PixelFormat f) {
  switch (f) {
    case core::PixelFormat::kRgb8:
      return {GL_RGB8, GL_RGB, 1};
    case core::PixelFormat::kBgr8:
      return {GL_RGBA8, GL_BGR, 1};
    case core::PixelFormat::kBgra8:
      return {GL_RGBA8, GL_BGRA, 1};
    case core::PixelFormat::kGray8:
      return {GL_R8, GL_RED, 1};
    case core::PixelFormat::kYuyv:
      return {GL_RGBA8, GL_RGBA, 2};
  }
  return {GL_RGB8, GL_RGB, 1};
}

GLuint makeTexture(GLint internal_format, int w, int h, GLenum format, GLint filter) {
  GLuint tex = 0;
  glGenTextures(1, &tex);
  glBindTexture(GL_TEXTURE_2D, tex);
  glTexImage2D(GL_TEXTURE_2D, 0, internal_format, w, h, 0, format, GL_UNSIGNED_BYTE, nullptr);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, filter);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, filter);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  return tex;
}

// `CAM_MODEL` defined right after the #version line; `#line 2` keeps the driver's line numbers
// those of the file.
core::Status defineCameraModel(ShaderSource& shader, core::DistortionModel model) {
  const std::size_t end_of_version = shader.text.find('\n');
  if (end_of_version == std::string::npos)
    return core::Error{"shader " + shader.name + " (" + shader.origin + ") has no #version line"};
  shader.text.insert(
      end_of_version + 1,
      "#define CAM_MODEL " + std::to_string(static_cast<int>(model)) + "\n#line 2\n");
  return {};
}

// The lens-table (or mesh) shaders with this eye's camera model compiled in (no per-pixel model
// branch); the mesh has it in the vertex shader, the table in the fragment shader.
core::Result<GlProgram> buildEyeProgram(ShaderSource vert, ShaderSource frag,
                                        core::DistortionModel model, bool in_vertex) {
  if (auto st = defineCameraModel(in_vertex ? vert : frag, model); !st) return st.error();
  return GlProgram::build(vert, frag);
}

std::string glErrorText(GLenum e) {
  char code[16];
  std::snprintf(code, sizeof code, "0x%04x", static_cast<unsigned>(e));
  return code;
}

}  // namespace

struct DistortionRenderer::Gl {
  ShaderSource vert;
  // Lens-table path: one program per eye with its camera model compiled in, and the texture of
  // lens tangents (rebuilt from `lens_table` on a re-tune, never per frame).
  std::optional<ShaderSource> table_frag;
  std::array<std::optional<GlProgram>, 2> eye_programs;
  std::array<core::DistortionModel, 2> eye_models{};
  std::array<GLint, 2> loc_eye_R{-1, -1};
  GLuint lens_tex = 0;
  std::vector<float> lens_table;
  // Mesh path (mesh_cell_px > 0): the eye programs are distortion_mesh.vert/.frag, and each eye
  // has its own vertex array of lens tangents (rebuilt on a re-tune, never per frame).
  int mesh_max_cell_px = 0;
  double mesh_tolerance_px = 0;
  int mesh_cell_px = 0;  // as refined for the current mapping
  std::optional<ShaderSource> mesh_vert;
  std::array<GLuint, 2> mesh_vao{}, mesh_vbo{}, mesh_ibo{};
  std::array<GLsizei, 2> mesh_index_count{};
  std::array<LensMesh, 2> meshes;
  // Direct path: the whole mapping in one program for both eyes.
  std::optional<GlProgram> distortion;
  std::optional<GlProgram> yuyv;  // only for YUYV input
  GLuint vao = 0;
  GLuint upload_tex = 0;  // what the PBO writes (the frame itself, or the YUYV pairs)
  GLuint frame_tex = 0;   // RGB frame the distortion pass samples (== upload_tex unless YUYV)
  GLuint convert_fbo = 0;
  std::vector<GLuint> pbos;
  std::size_t next_pbo = 0;
  std::size_t frame_bytes = 0;
  UploadFormat upload{};
  int upload_w = 0;
  GLint loc_R_cam_eye = -1;
  GpuTimerRing timers;

  explicit Gl(ShaderSource v) : vert(std::move(v)) {}
  ~Gl() {
    if (lens_tex) glDeleteTextures(1, &lens_tex);
    for (std::size_t e = 0; e < 2; ++e) {
      if (mesh_ibo[e]) glDeleteBuffers(1, &mesh_ibo[e]);
      if (mesh_vbo[e]) glDeleteBuffers(1, &mesh_vbo[e]);
      if (mesh_vao[e]) glDeleteVertexArrays(1, &mesh_vao[e]);
    }
    if (!pbos.empty()) glDeleteBuffers(static_cast<GLsizei>(pbos.size()), pbos.data());
    if (convert_fbo) glDeleteFramebuffers(1, &convert_fbo);
    if (frame_tex && frame_tex != upload_tex) glDeleteTextures(1, &frame_tex);
    if (upload_tex) glDeleteTextures(1, &upload_tex);
    if (vao) glDeleteVertexArrays(1, &vao);
  }
};

DistortionRenderer::DistortionRenderer(const DistortionSetup& setup, core::PixelFormat format)
    : setup_(setup), format_(format) {}

DistortionRenderer::~DistortionRenderer() = default;

core::Result<std::unique_ptr<DistortionRenderer>> DistortionRenderer::create(
    const DistortionSetup& setup, core::PixelFormat format, const GpuRendererOptions& options) {
  if (options.pbo_count < 1 || options.pbo_count > 8)
    return core::Error{"renderer pbo_count " + std::to_string(options.pbo_count) +
                       " is outside [1, 8]"};
  if (options.mesh_cell_px < 0 || options.mesh_cell_px > 256)
    return core::Error{"renderer mesh_cell_px " + std::to_string(options.mesh_cell_px) +
                       " is outside [0, 256]"};
  if (format == core::PixelFormat::kYuyv && setup.frame_w_px % 2 != 0)
    return core::Error{"YUYV frames need an even width, got " + std::to_string(setup.frame_w_px)};
  auto vert = loadShaderSource("fullscreen.vert", options.shader_dir);
  if (!vert) return vert.error();
  std::unique_ptr<DistortionRenderer> r(new DistortionRenderer(setup, format));  // private ctor
  r->gl_ = std::make_unique<Gl>(*vert);
  Gl& gl = *r->gl_;
  if (options.lens_table && options.mesh_cell_px > 0) {
    auto mvert = loadShaderSource("distortion_mesh.vert", options.shader_dir);
    if (!mvert) return mvert.error();
    auto frag = loadShaderSource("distortion_mesh.frag", options.shader_dir);
    if (!frag) return frag.error();
    gl.mesh_vert = std::move(*mvert);
    gl.table_frag = std::move(*frag);
    gl.mesh_max_cell_px = options.mesh_cell_px;
    gl.mesh_tolerance_px = options.mesh_tolerance_px;
    glGenVertexArrays(2, gl.mesh_vao.data());
    glGenBuffers(2, gl.mesh_vbo.data());
    glGenBuffers(2, gl.mesh_ibo.data());
  } else if (options.lens_table) {
    auto frag = loadShaderSource("distortion.frag", options.shader_dir);
    if (!frag) return frag.error();
    gl.table_frag = std::move(*frag);
    glGenTextures(1, &gl.lens_tex);
    glBindTexture(GL_TEXTURE_2D, gl.lens_tex);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RG32F, setup.display_w_px, setup.display_h_px, 0, GL_RG,
                 GL_FLOAT, nullptr);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  } else {
    auto frag = loadShaderSource("distortion_direct.frag", options.shader_dir);
    if (!frag) return frag.error();
    auto program = GlProgram::build(*vert, *frag);
    if (!program) return program.error();
    gl.distortion.emplace(std::move(*program));
    gl.loc_R_cam_eye = gl.distortion->uniform("u_R_cam_eye");
  }
  if (format == core::PixelFormat::kYuyv) {
    auto conv = loadShaderSource("yuyv_to_rgb.frag", options.shader_dir);
    if (!conv) return conv.error();
    auto conv_program = GlProgram::build(*vert, *conv);
    if (!conv_program) return conv_program.error();
    gl.yuyv.emplace(std::move(*conv_program));
  }
  glGenVertexArrays(1, &gl.vao);

  gl.upload = uploadFormat(format);
  gl.upload_w = setup.frame_w_px / gl.upload.texture_w_divisor;
  const GLint upload_filter = format == core::PixelFormat::kYuyv ? GL_NEAREST : GL_LINEAR;
  gl.upload_tex = makeTexture(gl.upload.internal_format, gl.upload_w, setup.frame_h_px,
                              gl.upload.format, upload_filter);
  if (format == core::PixelFormat::kGray8) {
    const GLint swizzle[] = {GL_RED, GL_RED, GL_RED, GL_ONE};
    glTexParameteriv(GL_TEXTURE_2D, GL_TEXTURE_SWIZZLE_RGBA, swizzle);
  }
  gl.frame_tex = gl.upload_tex;
  if (format == core::PixelFormat::kYuyv) {
    gl.frame_tex = makeTexture(GL_RGB8, setup.frame_w_px, setup.frame_h_px, GL_RGB, GL_LINEAR);
    glGenFramebuffers(1, &gl.convert_fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, gl.convert_fbo);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, gl.frame_tex, 0);
    const GLenum st = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    if (st != GL_FRAMEBUFFER_COMPLETE)
      return core::Error{"YUYV conversion framebuffer incomplete (status " + glErrorText(st) + ")"};
    glUseProgram(gl.yuyv->id());
    glUniform1i(gl.yuyv->uniform("u_yuyv"), 0);
    glUniform1f(gl.yuyv->uniform("u_frame_h_px"), static_cast<float>(setup.frame_h_px));
  }

  gl.frame_bytes = static_cast<std::size_t>(setup.frame_w_px) *
                   static_cast<std::size_t>(setup.frame_h_px) *
                   static_cast<std::size_t>(core::bytesPerPixel(format));
  gl.pbos.resize(static_cast<std::size_t>(options.pbo_count));
  glGenBuffers(options.pbo_count, gl.pbos.data());
  for (GLuint pbo : gl.pbos) {
    glBindBuffer(GL_PIXEL_UNPACK_BUFFER, pbo);
    glBufferData(GL_PIXEL_UNPACK_BUFFER, static_cast<GLsizeiptr>(gl.frame_bytes), nullptr,
                 GL_STREAM_DRAW);
  }
  glBindBuffer(GL_PIXEL_UNPACK_BUFFER, 0);

  if (auto st = r->uploadMappingUniforms(); !st) return st.error();
  if (const GLenum e = glGetError(); e != GL_NO_ERROR)
    return core::Error{"GL error " + glErrorText(e) + " while creating the distortion renderer"};
  return r;
}

// Compiles an eye's program if its camera model changed, sets every uniform but the rotation and
// rebuilds the lens texture. Looks uniforms up by name and allocates: at creation and on a lens
// re-tune, never per frame.
core::Status DistortionRenderer::uploadLensTable() {
  Gl& gl = *gl_;
  auto f = [](double v) { return static_cast<float>(v); };
  const bool mesh = gl.mesh_vert.has_value();
  for (std::size_t e = 0; e < 2; ++e) {
    const EyeMapping& m = setup_.eyes[e];
    if (!gl.eye_programs[e] || gl.eye_models[e] != m.camera.model) {
      auto p = mesh ? buildEyeProgram(*gl.mesh_vert, *gl.table_frag, m.camera.model, true)
                    : buildEyeProgram(gl.vert, *gl.table_frag, m.camera.model, false);
      if (!p) return p.error();
      gl.eye_programs[e].emplace(std::move(*p));
      gl.eye_models[e] = m.camera.model;
    }
    const GlProgram& p = *gl.eye_programs[e];
    glUseProgram(p.id());
    glUniform1i(p.uniform("u_frame"), 0);
    glUniform1i(p.uniform("u_lens_tangent"), 1);
    glUniform2f(p.uniform("u_frame_px"), f(setup_.frame_w_px), f(setup_.frame_h_px));
    glUniform1f(p.uniform("u_display_h_px"), f(setup_.display_h_px));
    glUniform1f(p.uniform("u_edge_fade_px"), f(setup_.edge_fade_px));
    glUniform3f(p.uniform("u_aberration"), f(m.lens.aberration[0]), f(m.lens.aberration[1]),
                f(m.lens.aberration[2]));
    const auto& c = m.camera;
    glUniform2f(p.uniform("u_cam_f_px"), f(c.fx_px), f(c.fy_px));
    glUniform2f(p.uniform("u_cam_c_px"), f(c.cx_px), f(c.cy_px));
    glUniform4f(p.uniform("u_cam_d0"), f(c.distortion[0]), f(c.distortion[1]), f(c.distortion[2]),
                f(c.distortion[3]));
    glUniform4f(p.uniform("u_cam_d1"), f(c.distortion[4]), f(c.distortion[5]), f(c.distortion[6]),
                f(c.distortion[7]));
    glUniform2f(p.uniform("u_cam_size_px"), f(c.width_px), f(c.height_px));
    glUniform1f(p.uniform("u_cam_x0_px"), f(m.camera_x0_px));
    gl.loc_eye_R[e] = p.uniform("u_R_cam_eye");
  }
  glUseProgram(0);
  if (mesh) return uploadLensMesh();
  buildLensTangentTable(setup_, gl.lens_table);
  glBindBuffer(GL_PIXEL_UNPACK_BUFFER, 0);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
  glBindTexture(GL_TEXTURE_2D, gl.lens_tex);
  glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, setup_.display_w_px, setup_.display_h_px, GL_RG, GL_FLOAT,
                  gl.lens_table.data());
  rotations_dirty_ = true;
  if (const GLenum e = glGetError(); e != GL_NO_ERROR)
    return core::Error{"GL error " + glErrorText(e) + " while uploading the lens table"};
  return {};
}

// Mesh path: each eye's vertices and triangles, and the viewport size its vertex shader divides by.
core::Status DistortionRenderer::uploadLensMesh() {
  Gl& gl = *gl_;
  gl.mesh_cell_px = lensMeshCellPx(setup_, gl.mesh_max_cell_px, gl.mesh_tolerance_px);
  for (std::size_t e = 0; e < 2; ++e) {
    LensMesh& mesh = gl.meshes[e];
    buildLensMesh(setup_, static_cast<int>(e), gl.mesh_cell_px, mesh);
    const GlProgram& p = *gl.eye_programs[e];
    glUseProgram(p.id());
    glUniform2f(p.uniform("u_viewport_px"), static_cast<float>(mesh.viewport_w_px),
                static_cast<float>(mesh.viewport_h_px));
    glBindVertexArray(gl.mesh_vao[e]);
    glBindBuffer(GL_ARRAY_BUFFER, gl.mesh_vbo[e]);
    glBufferData(GL_ARRAY_BUFFER,
                 static_cast<GLsizeiptr>(mesh.vertices.size() * sizeof(LensMeshVertex)),
                 mesh.vertices.data(), GL_STATIC_DRAW);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, gl.mesh_ibo[e]);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER,
                 static_cast<GLsizeiptr>(mesh.indices.size() * sizeof(std::uint32_t)),
                 mesh.indices.data(), GL_STATIC_DRAW);
    const auto stride = static_cast<GLsizei>(sizeof(LensMeshVertex));
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, stride,
                          reinterpret_cast<const void*>(offsetof(LensMeshVertex, viewport_x_px)));
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 2, GL_FLOAT, GL_FALSE, stride,
                          reinterpret_cast<const void*>(offsetof(LensMeshVertex, tangent_x)));
    gl.mesh_index_count[e] = static_cast<GLsizei>(mesh.indices.size());
  }
  glBindVertexArray(0);
  glBindBuffer(GL_ARRAY_BUFFER, 0);
  glUseProgram(0);
  rotations_dirty_ = true;
  if (const GLenum e = glGetError(); e != GL_NO_ERROR)
    return core::Error{"GL error " + glErrorText(e) + " while uploading the distortion mesh"};
  return {};
}

// Direct path: every uniform, looked up by name (allocates): at creation and on a re-tune.
core::Status DistortionRenderer::uploadMappingUniforms() {
  Gl& gl = *gl_;
  if (gl.table_frag) return uploadLensTable();
  const GlProgram& prog = *gl.distortion;
  glUseProgram(prog.id());
  glUniform1i(prog.uniform("u_frame"), 0);
  glUniform2f(prog.uniform("u_frame_px"), static_cast<float>(setup_.frame_w_px),
              static_cast<float>(setup_.frame_h_px));
  glUniform1f(prog.uniform("u_display_h_px"), static_cast<float>(setup_.display_h_px));
  glUniform1f(prog.uniform("u_edge_fade_px"), static_cast<float>(setup_.edge_fade_px));
  for (int e = 0; e < 2; ++e) {
    const EyeMapping& m = setup_.eyes[static_cast<std::size_t>(e)];
    auto loc = [&](const char* name) {
      return prog.uniform((std::string(name) + "[" + std::to_string(e) + "]").c_str());
    };
    auto f = [](double v) { return static_cast<float>(v); };
    glUniform1f(loc("u_viewport_x0_px"), f(m.lens.viewport_x0_px));
    glUniform2f(loc("u_viewport_px"), f(m.lens.viewport_w_px), f(m.lens.viewport_h_px));
    glUniform2f(loc("u_viewport_m"), f(m.lens.viewport_m.x()), f(m.lens.viewport_m.y()));
    glUniform2f(loc("u_center_m"), f(m.lens.center_m.x()), f(m.lens.center_m.y()));
    glUniform1f(loc("u_warp_scale_m"), f(m.lens.warp_scale_m));
    glUniform1f(loc("u_eye_to_screen_m"), f(m.lens.eye_to_screen_m));
    glUniform4f(loc("u_k"), f(m.lens.k[0]), f(m.lens.k[1]), f(m.lens.k[2]), f(m.lens.k[3]));
    glUniform3f(loc("u_aberration"), f(m.lens.aberration[0]), f(m.lens.aberration[1]),
                f(m.lens.aberration[2]));
    const auto& c = m.camera;
    glUniform1i(loc("u_cam_model"), static_cast<int>(c.model));
    glUniform2f(loc("u_cam_f_px"), f(c.fx_px), f(c.fy_px));
    glUniform2f(loc("u_cam_c_px"), f(c.cx_px), f(c.cy_px));
    glUniform4f(loc("u_cam_d0"), f(c.distortion[0]), f(c.distortion[1]), f(c.distortion[2]),
                f(c.distortion[3]));
    glUniform4f(loc("u_cam_d1"), f(c.distortion[4]), f(c.distortion[5]), f(c.distortion[6]),
                f(c.distortion[7]));
    glUniform2f(loc("u_cam_size_px"), f(c.width_px), f(c.height_px));
    glUniform1f(loc("u_cam_x0_px"), f(m.camera_x0_px));
  }
  glUseProgram(0);
  rotations_dirty_ = true;
  return {};
}

core::Status DistortionRenderer::setMapping(const DistortionSetup& setup) {
  if (setup.display_w_px != setup_.display_w_px || setup.display_h_px != setup_.display_h_px ||
      setup.frame_w_px != setup_.frame_w_px || setup.frame_h_px != setup_.frame_h_px)
    return core::Error{"a new mapping must keep the display and frame sizes"};
  setup_ = setup;
  return uploadMappingUniforms();
}

core::Status DistortionRenderer::upload(const core::StereoFrame& frame) {
  if (frame.width_px != setup_.frame_w_px || frame.height_px != setup_.frame_h_px ||
      frame.format != format_)
    return core::Error{"frame " + std::to_string(frame.width_px) + "x" +
                       std::to_string(frame.height_px) + " " + core::pixelFormatName(frame.format) +
                       " does not match the renderer's " + std::to_string(setup_.frame_w_px) + "x" +
                       std::to_string(setup_.frame_h_px) + " " + core::pixelFormatName(format_)};
  if (frame.pixels.size() < gl_->frame_bytes)
    return core::Error{"frame buffer holds " + std::to_string(frame.pixels.size()) +
                       " bytes, its geometry needs " + std::to_string(gl_->frame_bytes)};
  const core::TimestampNs start_ns = core::Clock::nowNs();
  Gl& gl = *gl_;
  const GLuint pbo = gl.pbos[gl.next_pbo];
  gl.next_pbo = (gl.next_pbo + 1) % gl.pbos.size();
  glBindBuffer(GL_PIXEL_UNPACK_BUFFER, pbo);
  // Invalidating lets the driver hand out fresh storage instead of waiting for the last read.
  void* dst = glMapBufferRange(GL_PIXEL_UNPACK_BUFFER, 0, static_cast<GLsizeiptr>(gl.frame_bytes),
                               GL_MAP_WRITE_BIT | GL_MAP_INVALIDATE_BUFFER_BIT);
  if (dst) {
    std::memcpy(dst, frame.pixels.data(), gl.frame_bytes);
    glUnmapBuffer(GL_PIXEL_UNPACK_BUFFER);
  }
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glBindTexture(GL_TEXTURE_2D, gl.upload_tex);
  glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, gl.upload_w, setup_.frame_h_px, gl.upload.format,
                  GL_UNSIGNED_BYTE, nullptr);
  glBindBuffer(GL_PIXEL_UNPACK_BUFFER, 0);
  timing_.upload_ms = core::nsToMs(core::Clock::nowNs() - start_ns);
  if (!dst)
    return core::Error{"could not map the frame upload buffer (GL error " +
                       glErrorText(glGetError()) + ")"};
  return {};
}

void DistortionRenderer::setEyeRotations(const Eigen::Matrix3d& R_cam_eye_left,
                                         const Eigen::Matrix3d& R_cam_eye_right) {
  setup_.eyes[0].R_cam_eye = R_cam_eye_left;
  setup_.eyes[1].R_cam_eye = R_cam_eye_right;
  rotations_dirty_ = true;
}

void DistortionRenderer::draw() {
  const core::TimestampNs start_ns = core::Clock::nowNs();
  Gl& gl = *gl_;
  GLint target_fbo = 0;
  glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &target_fbo);
  glBindVertexArray(gl.vao);
  glDisable(GL_BLEND);
  glDisable(GL_DEPTH_TEST);
  gl.timers.begin(frame_index_);
  glActiveTexture(GL_TEXTURE0);
  if (gl.yuyv) {
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, gl.convert_fbo);
    glViewport(0, 0, setup_.frame_w_px, setup_.frame_h_px);
    glUseProgram(gl.yuyv->id());
    glBindTexture(GL_TEXTURE_2D, gl.upload_tex);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, static_cast<GLuint>(target_fbo));
  }
  float m[18] = {};
  if (rotations_dirty_) {
    for (int e = 0; e < 2; ++e)
      for (int c = 0; c < 3; ++c)
        for (int r = 0; r < 3; ++r)  // column-major, as GL expects
          m[e * 9 + c * 3 + r] =
              static_cast<float>(setup_.eyes[static_cast<std::size_t>(e)].R_cam_eye(r, c));
  }
  if (gl.mesh_vert) {
    glBindTexture(GL_TEXTURE_2D, gl.frame_tex);
    for (std::size_t e = 0; e < 2; ++e) {
      const LensMesh& mesh = gl.meshes[e];
      if (gl.mesh_index_count[e] == 0) continue;
      glViewport(mesh.viewport_x0_px, 0, mesh.viewport_w_px, mesh.viewport_h_px);
      glUseProgram(gl.eye_programs[e]->id());
      if (rotations_dirty_) glUniformMatrix3fv(gl.loc_eye_R[e], 1, GL_FALSE, m + 9 * e);
      glBindVertexArray(gl.mesh_vao[e]);
      glDrawElements(GL_TRIANGLES, gl.mesh_index_count[e], GL_UNSIGNED_INT, nullptr);
    }
    glBindVertexArray(gl.vao);
    glViewport(0, 0, setup_.display_w_px, setup_.display_h_px);
  } else if (gl.table_frag) {
    glActiveTexture(GL_TEXTURE1);
    glBindTexture(GL_TEXTURE_2D, gl.lens_tex);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, gl.frame_tex);
    // Each eye's viewport: the columns mapDisplayPixel() gives that eye.
    const int split_px = std::clamp(setup_.eyes[1].lens.viewport_x0_px, 0, setup_.display_w_px);
    for (int e = 0; e < 2; ++e) {
      const int x0 = e == 0 ? 0 : split_px;
      const int w = e == 0 ? split_px : setup_.display_w_px - split_px;
      if (w <= 0) continue;
      glViewport(x0, 0, w, setup_.display_h_px);
      glUseProgram(gl.eye_programs[static_cast<std::size_t>(e)]->id());
      if (rotations_dirty_)
        glUniformMatrix3fv(gl.loc_eye_R[static_cast<std::size_t>(e)], 1, GL_FALSE, m + 9 * e);
      glDrawArrays(GL_TRIANGLES, 0, 3);
    }
    glViewport(0, 0, setup_.display_w_px, setup_.display_h_px);
  } else {
    glViewport(0, 0, setup_.display_w_px, setup_.display_h_px);
    glUseProgram(gl.distortion->id());
    if (rotations_dirty_) glUniformMatrix3fv(gl.loc_R_cam_eye, 2, GL_FALSE, m);
    glBindTexture(GL_TEXTURE_2D, gl.frame_tex);
    glDrawArrays(GL_TRIANGLES, 0, 3);
  }
  rotations_dirty_ = false;
  gl.timers.end();
  timing_.display_index = frame_index_++;
  pollGpuTiming();
  timing_.draw_ms = core::nsToMs(core::Clock::nowNs() - start_ns);
}

int DistortionRenderer::meshCellPx() const {
  return gl_->mesh_vert ? gl_->mesh_cell_px : 0;
}

void DistortionRenderer::finish() {
  glFinish();
}

void DistortionRenderer::pollGpuTiming() {
  gl_->timers.poll();
  timing_.gpu_ms = gl_->timers.newestMs();
  timing_.gpu_display_index = gl_->timers.newestIndex();
}

core::Result<std::unique_ptr<OffscreenTarget>> OffscreenTarget::create(int width_px,
                                                                       int height_px) {
  std::unique_ptr<OffscreenTarget> t(new OffscreenTarget());  // private ctor
  t->width_px_ = width_px;
  t->height_px_ = height_px;
  t->color_ = makeTexture(GL_RGBA8, width_px, height_px, GL_RGBA, GL_NEAREST);
  glGenFramebuffers(1, &t->fbo_);
  glBindFramebuffer(GL_FRAMEBUFFER, t->fbo_);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, t->color_, 0);
  const GLenum st = glCheckFramebufferStatus(GL_FRAMEBUFFER);
  if (st != GL_FRAMEBUFFER_COMPLETE)
    return core::Error{"offscreen " + std::to_string(width_px) + "x" + std::to_string(height_px) +
                       " framebuffer incomplete (status " + glErrorText(st) + ")"};
  t->rows_.resize(static_cast<std::size_t>(width_px) * static_cast<std::size_t>(height_px) * 4);
  return t;
}

OffscreenTarget::~OffscreenTarget() {
  if (fbo_) glDeleteFramebuffers(1, &fbo_);
  if (color_) glDeleteTextures(1, &color_);
}

void OffscreenTarget::bind() {
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
}

void OffscreenTarget::readBack(RgbImage& out) {
  glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo_);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, width_px_, height_px_, GL_RGBA, GL_UNSIGNED_BYTE, rows_.data());
  out.resize(width_px_, height_px_);
  for (int y = 0; y < height_px_; ++y) {
    const std::uint8_t* src = rows_.data() + static_cast<std::size_t>(height_px_ - 1 - y) *
                                                 static_cast<std::size_t>(width_px_) * 4;
    std::uint8_t* dst = out.at(0, y);
    for (int x = 0; x < width_px_; ++x) {
      dst[3 * x] = src[4 * x];
      dst[3 * x + 1] = src[4 * x + 1];
      dst[3 * x + 2] = src[4 * x + 2];
    }
  }
}

}  // namespace periscope::renderer
