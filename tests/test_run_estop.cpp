// tests/test_run_estop.cpp — `periscope run`'s stop inputs that need no window focus (the
// control socket `periscope estop` sends to, a joystick button) and the stop commanded from
// other threads while the render loop is slow: every stop acts, none waits for a frame.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <linux/joystick.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstring>
#include <fstream>
#include <thread>

#include "app/src/app_config.h"
#include "app/src/run/run_session.h"
#include "app/src/run/stop_relay.h"
#include "teleop/estop_socket.h"
#include "teleop/operator_input.h"
#include "test_support.h"

namespace periscope::app::run {
namespace {

std::filesystem::path freshDir(const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() /
             ("periscope_test_run_estop_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

AppConfig configFor(const std::filesystem::path& dir, std::vector<std::string> extra) {
  std::vector<std::string> o = {
      "display.mode=headless",
      "display.window_width_px=480",
      "display.window_height_px=270",
      "audio.enabled=false",
      "telemetry.enabled=false",
      "run.engage_at_start=true",
      "run.seconds=20",
      // These runs slow the render loop to 200 ms a frame on purpose: at the default 250 ms
      // that alone would count as a video stall and disengage the arm.
      "safety.hold_on_video_stall_ms=2000",
      "run.estop_socket=\"" + (dir / "estop.sock").string() + "\"",
  };
  o.insert(o.end(), extra.begin(), extra.end());
  auto loaded = loadAppConfig(std::nullopt, o);
  EXPECT_TRUE(loaded.ok()) << (loaded.ok() ? "" : loaded.error().message);
  return loaded.ok() ? loaded->config : AppConfig{};
}

// Runs with a render loop slowed to `frame_sleep_ms` per frame; once the arm streams, `stop`
// is called once from the test's own thread (not the render thread). Returns the status of
// the last frame and the time from the stop to the status showing it latched.
struct StopRun {
  teleop::RobotLoopStatus last;
  core::TimestampNs stop_ns = 0;        // when the test thread began the stop
  std::uint64_t targets_when_seen = 0;  // at the first frame showing the stop
};

StopRun runAndStop(const AppConfig& cfg, int frame_sleep_ms, const std::function<void()>& stop) {
  StopRun out;
  std::atomic<bool> streaming{false};
  std::atomic<core::TimestampNs> stop_ns{0};
  int frames_after = 0;
  RunHooks hooks;
  hooks.on_frame = [&](const teleop::FrameRecord&, RunControl& c) {
    out.last = c.robotStatus();
    if (out.last.targets_sent > 20) streaming = true;
    if (out.last.emergency_stop && frames_after++ == 0)
      out.targets_when_seen = out.last.targets_sent;
    if (frames_after > 3) c.quit();
    std::this_thread::sleep_for(std::chrono::milliseconds(frame_sleep_ms));
  };
  std::thread stopper([&] {
    const auto give_up = core::Clock::nowNs() + 20 * core::kNsPerS;
    while (!streaming && core::Clock::nowNs() < give_up)
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    stop_ns = core::Clock::nowNs();
    stop();
  });
  auto summary = runPeriscope(cfg, hooks);
  stopper.join();
  EXPECT_TRUE(summary.ok()) << summary.error().message;
  out.stop_ns = stop_ns;
  return out;
}

TEST(RunEstop, ControlSocketStopHoldsTheArmWithoutAWindow) {
  const auto dir = freshDir("socket");
  const AppConfig cfg = configFor(dir, {});
  core::Result<teleop::EstopAck> ack = core::Error{"not sent"};
  const auto r = runAndStop(cfg, 200, [&] {
    // A slow frame is in progress: the socket's thread must act (and answer) without it.
    ack = teleop::sendEstop((dir / "estop.sock").string());
  });
  ASSERT_TRUE(ack.ok()) << ack.error().message;
  EXPECT_EQ(ack->pid, ::getpid());
  EXPECT_TRUE(r.last.emergency_stop);
  EXPECT_FALSE(r.last.engaged);
  EXPECT_EQ(r.last.estop_count, 1u);
  ASSERT_NE(r.last.estop_ns, 0);
  // The stop's own time: when the socket thread received it, long before the next frame.
  EXPECT_LT(r.last.estop_ns - r.stop_ns, 100 * core::kNsPerMs);
  EXPECT_EQ(r.last.targets_sent, r.targets_when_seen) << "targets kept flowing after the stop";
  EXPECT_FALSE(std::filesystem::exists(dir / "estop.sock")) << "the socket file outlived the run";
  // Nobody listening any more: `periscope estop` says so.
  const auto late = teleop::sendEstop((dir / "estop.sock").string());
  ASSERT_FALSE(late.ok());
  EXPECT_NE(late.error().message.find("no run answered within 200 ms"), std::string::npos)
      << late.error().message;
  EXPECT_NE(late.error().message.find("estop.sock"), std::string::npos);
}

// `periscope estop` itself, at the default path (this test process's own XDG_RUNTIME_DIR, see
// tests/private_runtime_dir.cpp): 0 and "arm held at ... by run <pid>" only with a run that
// answered; no run: non-zero. A config that does not parse changes neither.
TEST(RunEstop, EstopCommandExitsZeroOnlyOnTheRunsAnswer) {
  const auto dir = freshDir("command");
  { std::ofstream(dir / "broken.toml") << "[safety\nthis is not toml\n"; }
  const std::string estop =
      std::string(PERISCOPE_EXE) + " --config '" + (dir / "broken.toml").string() + "' estop";
  const auto none = test::runCommand(estop);
  EXPECT_NE(none.exit_code, 0) << none.out;
  EXPECT_NE(none.out.find("no run answered within 200 ms"), std::string::npos) << none.out;
  EXPECT_NE(none.out.find(teleop::defaultEstopSocketPath()), std::string::npos) << none.out;

  AppConfig cfg = configFor(dir, {});
  cfg.run.estop_socket.clear();  // the default path
  test::CliRun sent;
  const auto r = runAndStop(cfg, 200, [&] { sent = test::runCommand(estop); });
  EXPECT_EQ(sent.exit_code, 0) << sent.out;
  EXPECT_NE(sent.out.find("arm held at "), std::string::npos) << sent.out;
  EXPECT_NE(sent.out.find(" by run " + std::to_string(::getpid())), std::string::npos) << sent.out;
  EXPECT_TRUE(r.last.emergency_stop);
  EXPECT_EQ(r.last.estop_count, 1u);
}

// A socket that takes the datagram but never answers (a squatter's, a hung process): the
// command must not claim the stop.
TEST(RunEstop, ASocketThatDoesNotAnswerIsNotAStop) {
  const auto dir = freshDir("mute");
  const auto path = (dir / "mute.sock").string();
  const int s = ::socket(AF_UNIX, SOCK_DGRAM, 0);
  sockaddr_un sa{};
  sa.sun_family = AF_UNIX;
  std::strncpy(sa.sun_path, path.c_str(), sizeof(sa.sun_path) - 1);
  ASSERT_EQ(::bind(s, reinterpret_cast<sockaddr*>(&sa), sizeof(sa)), 0);
  const auto r = test::runCommand(std::string(PERISCOPE_EXE) + " estop --socket '" + path + "'");
  ::close(s);
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find("no run answered within 200 ms"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("NOT confirmed"), std::string::npos) << r.out;
}

constexpr uid_t kNobody = 65534;

// As another user (nobody): in `base` (a /tmp-like sticky directory), the default path's
// directory, and a socket in it, the way a second local user would squat it.
void squatAsNobody(const std::filesystem::path& base, const std::string& dir_name) {
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    if (::setgid(kNobody) != 0 || ::setuid(kNobody) != 0) ::_exit(10);
    const std::string dir = (base / dir_name).string();
    if (::mkdir(dir.c_str(), 0777) != 0) ::_exit(11);
    const int s = ::socket(AF_UNIX, SOCK_DGRAM, 0);
    sockaddr_un sa{};
    sa.sun_family = AF_UNIX;
    const std::string path = dir + "/estop.sock";
    std::strncpy(sa.sun_path, path.c_str(), sizeof(sa.sun_path) - 1);
    ::_exit(::bind(s, reinterpret_cast<sockaddr*>(&sa), sizeof(sa)) == 0 ? 0 : 12);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
      << "the squatter (uid 65534) failed: " << WEXITSTATUS(status) << " (needs root to setuid)";
}

// Without XDG_RUNTIME_DIR the default socket's directory is in TMPDIR (or /tmp), where anyone
// may create it first. A run must then refuse to start, naming the path and its owner, unless
// told to run without the socket.
TEST(RunEstop, ASquattedDefaultDirectoryRefusesTheStartNamingItsOwner) {
  if (::getuid() != 0) GTEST_SKIP() << "needs root to act as another user (nobody)";
  const auto base = freshDir("squat_tmp");
  ASSERT_EQ(::chmod(base.c_str(), 01777), 0);  // like /tmp
  const std::string saved_xdg = std::getenv("XDG_RUNTIME_DIR");
  ::unsetenv("XDG_RUNTIME_DIR");
  ::setenv("TMPDIR", base.c_str(), 1);
  const std::string dir_name = "periscope-estop-" + std::to_string(::getuid());
  squatAsNobody(base, dir_name);
  const std::string path = teleop::defaultEstopSocketPath();
  EXPECT_EQ(path, (base / dir_name / "estop.sock").string());

  AppConfig cfg = configFor(base, {});
  cfg.run.estop_socket.clear();
  const auto refused = runPeriscope(cfg, {});
  ASSERT_FALSE(refused.ok()) << "the run started without its stop input";
  const std::string& why = refused.error().message;
  EXPECT_NE(why.find((base / dir_name).string()), std::string::npos) << why;
  EXPECT_NE(why.find("uid 65534"), std::string::npos) << why;
  EXPECT_NE(why.find("--no-estop-socket"), std::string::npos) << why;
  // `periscope estop` sends to the squatter's socket, which does not answer: not a stop.
  const auto sent = teleop::sendEstop(path);
  EXPECT_FALSE(sent.ok());

  // Told to run without it (`--no-estop-socket` sets run.estop_socket = "off"): it starts.
  cfg.run.estop_socket = "off";
  cfg.run.seconds = 0.5;
  const auto started = runPeriscope(cfg, {});
  EXPECT_TRUE(started.ok()) << started.error().message;
  ::setenv("XDG_RUNTIME_DIR", saved_xdg.c_str(), 1);
  ::unsetenv("TMPDIR");
}

// In $XDG_RUNTIME_DIR: a socket file another user owns is refused the same way.
TEST(RunEstop, AStrangersSocketFileInTheRuntimeDirRefusesTheStart) {
  if (::getuid() != 0) GTEST_SKIP() << "needs root to chown to another user (nobody)";
  const auto dir = freshDir("squat_xdg");
  ASSERT_EQ(::chmod(dir.c_str(), 0700), 0);
  const std::string saved_xdg = std::getenv("XDG_RUNTIME_DIR");
  ::setenv("XDG_RUNTIME_DIR", dir.c_str(), 1);
  const auto path = dir / "periscope-estop.sock";
  const int s = ::socket(AF_UNIX, SOCK_DGRAM, 0);
  sockaddr_un sa{};
  sa.sun_family = AF_UNIX;
  std::strncpy(sa.sun_path, path.c_str(), sizeof(sa.sun_path) - 1);
  ASSERT_EQ(::bind(s, reinterpret_cast<sockaddr*>(&sa), sizeof(sa)), 0);
  ::close(s);
  ASSERT_EQ(::lchown(path.c_str(), kNobody, kNobody), 0);

  AppConfig cfg = configFor(dir, {});
  cfg.run.estop_socket.clear();
  const auto refused = runPeriscope(cfg, {});
  ::setenv("XDG_RUNTIME_DIR", saved_xdg.c_str(), 1);
  ASSERT_FALSE(refused.ok()) << "the run started without its stop input";
  EXPECT_NE(refused.error().message.find(path.string()), std::string::npos)
      << refused.error().message;
  EXPECT_NE(refused.error().message.find("uid 65534"), std::string::npos)
      << refused.error().message;
  EXPECT_TRUE(std::filesystem::exists(path)) << "a stranger's file was removed";
}

TEST(EstopSocket, TheDefaultDirectoryIsCreatedPrivateAndAnOpenOneRefused) {
  const auto base = freshDir("private_dir");
  const auto dir = (base / "mine").string();
  ASSERT_TRUE(teleop::preparePrivateDirectory(dir).ok());
  struct stat st {};
  ASSERT_EQ(::stat(dir.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0700u);
  ASSERT_EQ(::chmod(dir.c_str(), 0755), 0);
  const auto open = teleop::preparePrivateDirectory(dir);
  ASSERT_FALSE(open.ok());
  EXPECT_NE(open.error().message.find("0755"), std::string::npos) << open.error().message;
  std::filesystem::create_directory_symlink(base, base / "link");
  EXPECT_FALSE(teleop::preparePrivateDirectory((base / "link").string()).ok());
  // The socket itself: 0600, whatever the umask.
  auto sock =
      teleop::EstopSocket::start((base / "e.sock").string(), false, 0, [](core::TimestampNs) {});
  ASSERT_TRUE(sock.ok()) << sock.error().message;
  ASSERT_EQ(::stat((base / "e.sock").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
}

// A fake controller link that counts holds (the relay's view of the link).
class CountingLink final : public robotlink::RobotLink {
 public:
  core::Status sendTarget(const core::Pose&) override { return {}; }
  void hold() override { ++holds; }
  bool pollFeedback(core::Pose&, std::array<double, 6>&) override { return false; }
  bool hasFeedback() const override { return false; }
  std::string statusLine() const override { return "counting"; }
  std::atomic<int> holds{0};
};

// The stop inputs outlive the robot loop: once the loop is retired, a stop still holds the
// link (before, the socket ended first and a stop during shutdown reached nothing).
TEST(StopRelay, AStopAfterTheLoopEndedStillHoldsTheLink) {
  CountingLink link;
  StopRelay relay;
  relay.stop(1);  // before anything: nothing to hold, latched for the loop
  relay.attachLink(link);
  std::unique_ptr<teleop::RobotLoop> none;
  relay.retireLoop(none);
  relay.stop(2);
  EXPECT_EQ(link.holds.load(), 1);
  relay.detachLink();
  relay.stop(3);  // the link is gone: nothing is called
  EXPECT_EQ(link.holds.load(), 1);
}

TEST(RunEstop, JoystickButtonStopsTheArmWithoutAWindow) {
  const auto dir = freshDir("joystick");
  const auto js = dir / "js0";
  ASSERT_EQ(::mkfifo(js.c_str(), 0600), 0);
  // Held open for writing (like a joystick driver) so the run's end never sees a hang-up.
  const int w = ::open(js.c_str(), O_RDWR | O_NONBLOCK);
  ASSERT_GE(w, 0);
  const AppConfig cfg = configFor(
      dir, {"run.estop_joystick_device=\"" + js.string() + "\"", "run.estop_joystick_button=3"});
  const auto r = runAndStop(cfg, 200, [&] {
    const auto send = [&](std::uint8_t type, std::uint8_t number, std::int16_t value) {
      js_event e{};
      e.type = type;
      e.number = number;
      e.value = value;
      ASSERT_EQ(::write(w, &e, sizeof(e)), static_cast<ssize_t>(sizeof(e)));
    };
    send(JS_EVENT_BUTTON | JS_EVENT_INIT, 3, 1);  // initial state: not a press
    send(JS_EVENT_BUTTON, 1, 1);                  // another button
    send(JS_EVENT_AXIS, 3, 1);                    // an axis with the same number
    send(JS_EVENT_BUTTON, 3, 1);                  // the stop button: press...
    send(JS_EVENT_BUTTON, 3, 0);                  // ...and release
  });
  ::close(w);
  EXPECT_TRUE(r.last.emergency_stop);
  EXPECT_EQ(r.last.estop_count, 1u) << "only the configured button's press stops";
  EXPECT_LT(r.last.estop_ns - r.stop_ns, 100 * core::kNsPerMs);
}

// Stops from several threads at once while targets stream: every stop is counted, and once
// one has returned no target reaches the link (ThreadSanitizer runs this too).
TEST(RunEstop, StopInputsFromOtherThreadsAllAct) {
  const auto dir = freshDir("threads");
  const AppConfig cfg = configFor(dir, {"run.estop_socket=off"});
  std::atomic<int> sent{0};
  RunHooks hooks;
  teleop::RobotLoopStatus last;
  bool fired = false;
  std::vector<std::thread> threads;
  hooks.on_frame = [&](const teleop::FrameRecord&, RunControl& c) {
    last = c.robotStatus();
    if (!fired && last.targets_sent > 20) {
      fired = true;
      for (int t = 0; t < 4; ++t)
        threads.emplace_back([&c, &sent] {
          for (int i = 0; i < 25; ++i) {
            c.command(teleop::OperatorCommand::kEmergencyStop);
            ++sent;
          }
        });
      for (auto& t : threads) t.join();
    } else if (fired && last.estop_count == 100) {
      c.quit();
    }
  };
  auto summary = runPeriscope(cfg, hooks);
  ASSERT_TRUE(summary.ok()) << summary.error().message;
  EXPECT_EQ(sent.load(), 100);
  EXPECT_EQ(last.estop_count, 100u);
  EXPECT_TRUE(last.emergency_stop);
}

TEST(RunEstop, ABusySocketPathRefusesTheStart) {
  const auto dir = freshDir("busy");
  const auto path = (dir / "estop.sock").string();
  auto first = teleop::EstopSocket::start(path, false, 0, [](core::TimestampNs) {});
  ASSERT_TRUE(first) << first.error().message;
  auto second = teleop::EstopSocket::start(path, false, 0, [](core::TimestampNs) {});
  ASSERT_FALSE(second);
  EXPECT_NE(second.error().message.find("in use"), std::string::npos) << second.error().message;
  // The default path busy (another run of this user): the run does not start either.
  AppConfig cfg = configFor(dir, {});
  cfg.run.estop_socket = path;
  const auto refused = runPeriscope(cfg, {});
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find("in use"), std::string::npos);
  auto too_long = teleop::EstopSocket::start((dir / std::string(120, 'x')).string(), false, 0,
                                             [](core::TimestampNs) {});
  ASSERT_FALSE(too_long);
  // Not a socket: a file of ours is not removed to make room.
  { std::ofstream(dir / "plain") << "x"; }
  auto plain =
      teleop::EstopSocket::start((dir / "plain").string(), false, 0, [](core::TimestampNs) {});
  ASSERT_FALSE(plain);
  EXPECT_NE(plain.error().message.find("not a socket"), std::string::npos);
  teleop::EstopInputOptions o;
  o.joystick_device = (dir / "no-such-js").string();
  auto no_js = teleop::EstopInputs::start(o, [](core::TimestampNs, teleop::EstopSource) {});
  ASSERT_FALSE(no_js);
  EXPECT_NE(no_js.error().message.find("no-such-js"), std::string::npos);
}

}  // namespace
}  // namespace periscope::app::run
