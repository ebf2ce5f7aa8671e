// capture/src/media_backend_entry.cpp — libperiscope_media's one exported symbol: its entry table.
#include "capture/src/media_backend.h"

namespace {

const periscope::capture::detail::MediaBackendApi kApi = [] {
  namespace d = periscope::capture::detail;
  d::MediaBackendApi api;
  api.build_stamp = d::mediaBackendBuildStamp();
  api.make_file_source = &d::makeFileSourceInBackend;
  api.make_uvc_source = &d::makeUvcSourceInBackend;
  api.open_recording = &d::openRecordingInBackend;
  api.read_image = &d::readImageInBackend;
  api.write_image = &d::writeImageInBackend;
  api.open_video_reader = &d::openVideoReaderInBackend;
  api.open_video_writer = &d::openVideoWriterInBackend;
  return api;
}();

}  // namespace

extern "C" __attribute__((visibility("default"))) const void* periscope_media_backend_v1() {
  return &kApi;
}
