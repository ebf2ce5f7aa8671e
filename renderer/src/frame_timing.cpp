// renderer/src/frame_timing.cpp — the timer-query ring.
#include "renderer/frame_timing.h"

#include <GL/glew.h>

namespace periscope::renderer {

GpuTimerRing::GpuTimerRing() {
  glGenQueries(kSize, queries_.data());
  pending_index_.fill(-1);
  created_ns_ = core::Clock::nowNs();
}

GpuTimerRing::~GpuTimerRing() {
  glDeleteQueries(kSize, queries_.data());
}

void GpuTimerRing::begin(std::int64_t display_index) {
  const int slot = static_cast<int>(next_ % kSize);
  ++next_;
  if (pending_index_[static_cast<std::size_t>(slot)] >= 0) poll();
  if (pending_index_[static_cast<std::size_t>(slot)] >= 0) {
    active_slot_ = -1;  // still in flight after kSize frames: skip this frame's timing
    return;
  }
  glBeginQuery(GL_TIME_ELAPSED, queries_[static_cast<std::size_t>(slot)]);
  pending_index_[static_cast<std::size_t>(slot)] = display_index;
  active_slot_ = slot;
}

void GpuTimerRing::end() {
  if (active_slot_ < 0) return;
  glEndQuery(GL_TIME_ELAPSED);
  active_slot_ = -1;
}

void GpuTimerRing::poll() {
  for (int i = 0; i < kSize; ++i) {
    const auto s = static_cast<std::size_t>(i);
    if (pending_index_[s] < 0 || i == active_slot_) continue;
    GLint available = GL_FALSE;
    glGetQueryObjectiv(queries_[s], GL_QUERY_RESULT_AVAILABLE, &available);
    if (!available) continue;
    GLuint64 elapsed_ns = 0;
    glGetQueryObjectui64v(queries_[s], GL_QUERY_RESULT, &elapsed_ns);
    // Mesa llvmpipe 22.3 reports the first query after a framebuffer is first drawn as the
    // absolute clock (its start reads 0). No pass can outlast the ring itself: drop such results.
    const bool plausible =
        static_cast<core::DurationNs>(elapsed_ns) <= core::Clock::nowNs() - created_ns_;
    if (plausible && pending_index_[s] > newest_index_) {
      newest_index_ = pending_index_[s];
      newest_ms_ = static_cast<double>(elapsed_ns) / 1e6;
    }
    pending_index_[s] = -1;
  }
}

}  // namespace periscope::renderer
