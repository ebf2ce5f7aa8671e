// tests/test_capture_sessions.cpp — capture's loops and frame files without the binary: the
// record session's ends (source ended, failed, silent too long, a limit, nothing at all, a
// failed write), the calibration session's rejections and failures, and the offline renderer's
// frame files (a folder made with its first frame, patterns read in order, sizes and missing
// files named).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "capture/calibration_session.h"
#include "capture/frame_files.h"
#include "capture/record_session.h"
#include "step_source.h"
#include "test_support.h"

namespace periscope::capture {
namespace {

namespace fs = std::filesystem;
using test::flatFrames;
using test::StepSource;

struct Notes {
  std::vector<std::pair<NoteLevel, std::string>> lines;
  SessionNotes sink() {
    return [this](NoteLevel l, const std::string& s) { lines.emplace_back(l, s); };
  }
  int count(NoteLevel level) const {
    int n = 0;
    for (const auto& [l, s] : lines) n += l == level;
    return n;
  }
};

std::unique_ptr<Recorder> pngRecorder(const fs::path& dir) {
  auto r = Recorder::open(dir / "rec", 30);
  EXPECT_TRUE(r.ok()) << r.error().message;
  return r.ok() ? std::move(*r) : nullptr;
}

TEST(RecordSession, AnEndedSourceIsRecordedFrameByFrame) {
  const fs::path dir = test::freshTempDir("record_session_ended");
  StepSource source(flatFrames(5), core::SourceState::kEnded, "", 12);
  auto recorder = pngRecorder(dir);
  Notes notes;
  const RecordSession s = recordFromSource(source, *recorder, {}, notes.sink());
  EXPECT_EQ(s.outcome, RecordOutcome::kRecorded);
  EXPECT_EQ(s.written, 5);
  EXPECT_EQ(s.dropped, 0u);
  EXPECT_TRUE(s.errors.empty());
  EXPECT_FALSE(s.cut_short);
  EXPECT_EQ(s.last.state, core::SourceState::kEnded);
  EXPECT_EQ(source.starts, 1);
  EXPECT_EQ(source.stops, 1);
  EXPECT_TRUE(fs::exists(dir / "rec" / "frame_000004.png"));
  EXPECT_FALSE(fs::exists(dir / "rec" / "frame_000005.png"));
}

TEST(RecordSession, AFailedSourceEndsWithItsReasonAndKeepsItsFrames) {
  const fs::path dir = test::freshTempDir("record_session_failed");
  StepSource source(flatFrames(3), core::SourceState::kFailed, "cable pulled");
  auto recorder = pngRecorder(dir);
  const RecordSession s = recordFromSource(source, *recorder, {}, {});
  EXPECT_EQ(s.outcome, RecordOutcome::kSourceFailed);
  EXPECT_EQ(s.written, 3);
  ASSERT_EQ(s.errors.size(), 1u);
  EXPECT_EQ(s.errors[0], "source step failed: cable pulled");
}

TEST(RecordSession, ASilentSourceIsGivenUpAfterTheNoSignalTimeout) {
  const fs::path dir = test::freshTempDir("record_session_silent");
  StepSource source({}, core::SourceState::kNoSignal, "unplugged");
  auto recorder = pngRecorder(dir);
  RecordLimits limits;
  limits.no_signal_timeout_s = 0.2;
  const RecordSession s = recordFromSource(source, *recorder, limits, {});
  EXPECT_EQ(s.outcome, RecordOutcome::kSourceFailed);
  EXPECT_EQ(s.written, 0);
  ASSERT_EQ(s.errors.size(), 1u);
  EXPECT_EQ(s.errors[0], "no signal from step for 0.2 s: unplugged");
  EXPECT_FALSE(fs::exists(dir / "rec")) << "a recording that got nothing leaves nothing";
}

TEST(RecordSession, AFrameLimitStopsItAndNothingAtAllIsNoFrames) {
  const fs::path dir = test::freshTempDir("record_session_limit");
  StepSource many(flatFrames(10), core::SourceState::kEnded);
  auto recorder = pngRecorder(dir);
  RecordLimits limits;
  limits.max_frames = 4;
  const RecordSession s = recordFromSource(many, *recorder, limits, {});
  EXPECT_EQ(s.outcome, RecordOutcome::kRecorded);
  EXPECT_EQ(s.written, 4);

  StepSource empty({}, core::SourceState::kEnded, "end of file");
  auto second = Recorder::open(dir / "second", 30);
  ASSERT_TRUE(second.ok());
  const RecordSession none = recordFromSource(empty, **second, {}, {});
  EXPECT_EQ(none.outcome, RecordOutcome::kNoFrames);
  EXPECT_EQ(none.last.reason, "end of file") << "what the source last said, for the message";
}

TEST(RecordSession, AFailedWriteEndsItAtTheFramesWritten) {
  const fs::path dir = test::freshTempDir("record_session_write");
  std::vector<core::StereoFrame> frames = flatFrames(2);
  frames.push_back(flatFrames(1, 32, 32)[0]);  // another size: the recorder refuses it
  frames.push_back(flatFrames(1)[0]);
  StepSource source(frames, core::SourceState::kFailed, "never reached");
  auto recorder = pngRecorder(dir);
  const RecordSession s = recordFromSource(source, *recorder, {}, {});
  EXPECT_EQ(s.outcome, RecordOutcome::kWriteFailed);
  EXPECT_EQ(s.written, 2);
  ASSERT_EQ(s.errors.size(), 1u) << "the session stops at the failed write";
}

CalibrationSessionOptions recordingOptions(int views = 25) {
  CalibrationSessionOptions o;
  o.board = BoardSpec{7, 5, 20};
  o.views = views;
  o.live = false;
  o.source_label = "views.mkv";
  return o;
}

TEST(CalibrationSession, BoardlessViewsAreRejectedOneByOneAndTooFewFail) {
  StepSource source(flatFrames(5, 160, 60), core::SourceState::kEnded);
  Notes notes;
  const CalibrationSession s = calibrateFromSource(source, recordingOptions(), notes.sink());
  EXPECT_EQ(s.outcome, CalibrationOutcome::kTooFewViews);
  EXPECT_EQ(s.tried, 5);
  EXPECT_EQ(s.error, "only 0 usable views of 5 tried; need at least 4 (25 recommended)");
  ASSERT_EQ(notes.count(NoteLevel::kProgress), 5);
  EXPECT_EQ(notes.lines[4].second.rfind("view 5 rejected: left: ", 0), 0u) << notes.lines[4].second;
  EXPECT_EQ(source.stops, 1);
}

TEST(CalibrationSession, AFailedSourceIsNamedAsTheInputOrAsTheCamera) {
  StepSource failed(flatFrames(2, 160, 60), core::SourceState::kFailed, "decode error at 3");
  const CalibrationSession s = calibrateFromSource(failed, recordingOptions(), {});
  EXPECT_EQ(s.outcome, CalibrationOutcome::kSourceFailed);
  EXPECT_EQ(s.tried, 2) << "the frames before the failure are tried";
  EXPECT_EQ(s.error, "input views.mkv: decode error at 3");

  CalibrationSessionOptions live = recordingOptions();
  live.live = true;
  live.source_label = "uvc /dev/video9";
  StepSource dead({}, core::SourceState::kFailed, "gone");
  const CalibrationSession d = calibrateFromSource(dead, live, {});
  EXPECT_EQ(d.error, "uvc /dev/video9: gone") << "a live camera is named by its source";
}

core::StereoFrame rgbFrame(int w, int h, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
  core::StereoFrame f;
  f.resize(w, h, core::PixelFormat::kRgb8);
  for (std::size_t i = 0; i < f.pixels.size(); i += 3) {
    f.pixels[i] = r;
    f.pixels[i + 1] = g;
    f.pixels[i + 2] = b;
  }
  return f;
}

TEST(FrameFiles, AFolderIsMadeWithItsFirstFrameAndReadsBack) {
  const fs::path dir = test::freshTempDir("frame_files_folder");
  const fs::path out = dir / "out";
  { FrameFileWriter nothing((dir / "unused").string()); }
  EXPECT_FALSE(fs::exists(dir / "unused")) << "no frame, no folder";
  {
    FrameFileWriter writer(out.string());
    EXPECT_FALSE(fs::exists(out)) << "made with the first frame, not before";
    ASSERT_TRUE(writer.write(rgbFrame(16, 8, 200, 100, 50), 0).ok());
    ASSERT_TRUE(writer.write(rgbFrame(16, 8, 10, 20, 30), 1).ok());
  }
  EXPECT_TRUE(fs::exists(out / "frame_0000.png"));
  core::StereoFrame back;
  ASSERT_TRUE(readFolderFrame(out, 1, back).ok());
  EXPECT_EQ(back.format, core::PixelFormat::kBgr8);
  EXPECT_EQ(back.width_px, 16);
  EXPECT_EQ(back.pixels[0], 30) << "written RGB, read back BGR";
  EXPECT_EQ(back.pixels[2], 10);
  EXPECT_EQ(back.sequence, 1);
  const auto missing = readFolderFrame(out, 2, back);
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().message,
            "frame 2 (" + (out / "frame_0002.png").string() + ") is missing or unreadable");
}

TEST(FrameFiles, APatternIsReadInOrderAndAWrongSizeNamesTheFrame) {
  const fs::path dir = test::freshTempDir("frame_files_pattern");
  {
    FrameFileWriter writer((dir / "in").string());
    for (int i = 0; i < 3; ++i)
      ASSERT_TRUE(writer.write(rgbFrame(16, 8, static_cast<std::uint8_t>(i), 0, 0), i).ok());
  }
  const std::string pattern = (dir / "in" / "frame_%04d.png").string();
  auto reader = FrameFileReader::open(pattern, 16, 8);
  ASSERT_TRUE(reader.ok()) << reader.error().message;
  core::StereoFrame f;
  for (int i = 0; i < 3; ++i) {
    auto more = reader->next(f);
    ASSERT_TRUE(more.ok() && *more) << i;
    EXPECT_EQ(f.sequence, i);
    EXPECT_EQ(f.pixels[2], i) << "frame " << i << "'s red, in BGR order";
  }
  auto end = reader->next(f);
  ASSERT_TRUE(end.ok());
  EXPECT_FALSE(*end);
  EXPECT_TRUE(reader->truncation().empty());

  auto wrong = FrameFileReader::open(pattern, 20, 8);
  ASSERT_TRUE(wrong.ok());
  const auto e = wrong->next(f);
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.error().message, "input frame 0 (" + (dir / "in" / "frame_0000.png").string() +
                                   "): 16x8 but the camera model needs 20x8 (side by side)");
}

TEST(FrameFiles, MissingEmptyAndFolderInputsAreRefusedByName) {
  const fs::path dir = test::freshTempDir("frame_files_inputs");
  std::ofstream(dir / "empty.png").flush();
  struct Case {
    fs::path input;
    std::string says;
  };
  for (const Case& c : {Case{dir / "absent.png", "' does not exist"},
                        Case{dir / "empty.png", "' is empty (0 bytes)"},
                        Case{dir, "' is not a file (a folder? use DIR/%04d.png)"}}) {
    auto r = FrameFileReader::open(c.input.string(), 16, 8);
    ASSERT_FALSE(r.ok()) << c.input;
    EXPECT_EQ(r.error().message, "input '" + c.input.string() + c.says);
  }
  EXPECT_TRUE(isVideoPath("a/b.mkv"));
  EXPECT_FALSE(isVideoPath("a/b.png"));
  EXPECT_EQ(frameFileName(12), "frame_0012.png");
}

}  // namespace
}  // namespace periscope::capture
