// tests/jack_test_server.h — a private `jackd -d dummy` server per test process, stopped by PID.
//
// The server gets a unique name (periscope_test_<pid>_<n>), so parallel test processes never
// share one; JACK_DEFAULT_SERVER is pointed at it, which is how PortAudio's JACK host API and
// libjack clients find it. Also a libjack client that plays a test signal into ports and records
// others, for driving a passthrough from outside exactly as a microphone would.
#pragma once

#include <fcntl.h>
#include <jack/jack.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace periscope::testing {

// JACK2 keeps at most 8 servers in one machine-wide registry (/dev/shm/jack-shm-registry), and
// a server killed without its SIGTERM clean-up keeps its slot: beside other test processes'
// servers a start can fail ("Too many servers already active"). So a server that exits at once
// is started again under a fresh name until a deadline, and ready() false comes with error()
// quoting jackd's own last words. Construct it on a thread that outlives it (the test's own):
// jackd gets SIGTERM, and cleans up, when the thread that started it ends, so a test process
// killed by a timeout leaves neither a running orphan nor a stale registry slot behind.
class JackDummyServer {
 public:
  // Starts `jackd -n <name> -d dummy -r <rate> -p <period>` and waits until a client can join.
  explicit JackDummyServer(int period_frames = 64, int rate_hz = 48000,
                           std::chrono::seconds timeout = std::chrono::seconds(30)) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (int attempt = 0; !ready_; ++attempt) {
      if (attempt > 0) {
        // Another test's server may be about to stop and free a slot.
        std::this_thread::sleep_for(std::chrono::milliseconds(std::min(1000, 200 * attempt)));
      }
      if (std::chrono::steady_clock::now() >= deadline) break;
      startOnce(period_frames, rate_hz, deadline);
    }
  }
  ~JackDummyServer() {
    stop();
    std::error_code ignored;
    std::filesystem::remove(log_path_, ignored);
  }
  JackDummyServer(const JackDummyServer&) = delete;
  JackDummyServer& operator=(const JackDummyServer&) = delete;
  void stop() {
    if (pid_ <= 0) return;
    kill(pid_, SIGTERM);
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
  }
  bool ready() const { return ready_ && pid_ > 0; }
  const std::string& name() const { return name_; }
  // Why the server is not ready: what jackd said, or that it never took a client.
  const std::string& error() const { return error_; }

 private:
  // One start under a fresh name; ready_ or error_ says how it went.
  void startOnce(int period_frames, int rate_hz, std::chrono::steady_clock::time_point deadline) {
    static int counter = 0;
    name_ = "periscope_test_" + std::to_string(getpid()) + "_" + std::to_string(counter++);
    // jackd's banner and xrun notes would bury the test output: they go to a log file, read
    // back only to explain a failure.
    std::error_code ignored;
    std::filesystem::remove(log_path_, ignored);
    log_path_ = (std::filesystem::temp_directory_path() / (name_ + ".jackd.log")).string();
    // Everything the child needs is built before fork(): other threads may hold malloc or stdio
    // locks, so between fork and exec the child only makes async-signal-safe calls.
    const std::string rate = std::to_string(rate_hz), period = std::to_string(period_frames);
    const int log_fd = open(log_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    const pid_t parent = getpid();
    pid_ = fork();
    if (pid_ == 0) {
      prctl(PR_SET_PDEATHSIG, SIGTERM);
      if (getppid() != parent) _exit(126);  // the test died before the request took effect
      if (log_fd >= 0) {
        dup2(log_fd, STDOUT_FILENO);
        dup2(log_fd, STDERR_FILENO);
      }
      execlp("jackd", "jackd", "-n", name_.c_str(), "-d", "dummy", "-r", rate.c_str(), "-p",
             period.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
    if (log_fd >= 0) close(log_fd);
    if (pid_ < 0) {
      error_ = "fork failed for jackd";
      return;
    }
    setenv("JACK_DEFAULT_SERVER", name_.c_str(), 1);
    while (std::chrono::steady_clock::now() < deadline) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        error_ = "jackd -n " + name_ + " exited (" + exitText(status) + "): " + logTail();
        return;
      }
      jack_status_t st{};
      if (jack_client_t* c = jack_client_open("probe", JackNoStartServer, &st)) {
        jack_client_close(c);
        ready_ = true;
        error_.clear();
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    error_ = "jackd -n " + name_ + " took no client before the deadline: " + logTail();
    stop();
  }
  static std::string exitText(int status) {
    if (WIFEXITED(status)) return "status " + std::to_string(WEXITSTATUS(status));
    if (WIFSIGNALED(status)) return "signal " + std::to_string(WTERMSIG(status));
    return "stopped";
  }
  // jackd's last few lines, minus its copyright banner.
  std::string logTail() const {
    std::ifstream in(log_path_);
    std::vector<std::string> lines;
    for (std::string line; std::getline(in, line);) {
      if (line.empty() || line.find("opyright") != std::string::npos || line.find("jackdmp") == 0 ||
          line.find("free software") != std::string::npos ||
          line.find("certain conditions") != std::string::npos)
        continue;
      lines.push_back(line);
    }
    if (lines.empty()) return "(no output)";
    std::ostringstream out;
    const std::size_t first = lines.size() > 4 ? lines.size() - 4 : 0;
    for (std::size_t i = first; i < lines.size(); ++i) out << (i > first ? " | " : "") << lines[i];
    return out.str();
  }

  std::string name_, log_path_, error_ = "not started";
  pid_t pid_ = -1;
  bool ready_ = false;
};

// Plays a stereo signal into two destination ports and records two source ports, sample-locked
// in one JACK process callback (so the recorded delay is exact, in frames).
class JackSignalClient {
 public:
  JackSignalClient(const std::string& name, std::vector<float> left, std::vector<float> right,
                   std::size_t record_frames)
      : left_(std::move(left)),
        right_(std::move(right)),
        rec_left_(record_frames),
        rec_right_(record_frames) {
    client_ = jack_client_open(name.c_str(), JackNoStartServer, nullptr);
    if (!client_) return;
    out_[0] = jack_port_register(client_, "out_l", JACK_DEFAULT_AUDIO_TYPE, JackPortIsOutput, 0);
    out_[1] = jack_port_register(client_, "out_r", JACK_DEFAULT_AUDIO_TYPE, JackPortIsOutput, 0);
    in_[0] = jack_port_register(client_, "in_l", JACK_DEFAULT_AUDIO_TYPE, JackPortIsInput, 0);
    in_[1] = jack_port_register(client_, "in_r", JACK_DEFAULT_AUDIO_TYPE, JackPortIsInput, 0);
    jack_set_process_callback(client_, &JackSignalClient::process, this);
    jack_activate(client_);
  }
  ~JackSignalClient() {
    if (client_) {
      jack_deactivate(client_);
      jack_client_close(client_);
    }
  }
  bool ok() const { return client_ != nullptr; }
  std::string portName(bool output, int ch) const {
    return jack_port_name(output ? out_[ch] : in_[ch]);
  }
  void arm() { armed_.store(true, std::memory_order_release); }
  bool done() const { return done_.load(std::memory_order_acquire); }
  // Frames of the signal played since arm(), as of the last process callback.
  std::size_t played() const { return played_frames_.load(std::memory_order_acquire); }
  const std::vector<float>& recordedLeft() const { return rec_left_; }
  const std::vector<float>& recordedRight() const { return rec_right_; }

 private:
  static int process(jack_nframes_t n, void* arg) {
    auto* self = static_cast<JackSignalClient*>(arg);
    auto* ol = static_cast<float*>(jack_port_get_buffer(self->out_[0], n));
    auto* orr = static_cast<float*>(jack_port_get_buffer(self->out_[1], n));
    const auto* il = static_cast<const float*>(jack_port_get_buffer(self->in_[0], n));
    const auto* ir = static_cast<const float*>(jack_port_get_buffer(self->in_[1], n));
    const bool armed = self->armed_.load(std::memory_order_acquire);
    for (jack_nframes_t i = 0; i < n; ++i) {
      const bool playing = armed && self->played_ < self->left_.size();
      ol[i] = playing ? self->left_[self->played_] : 0.0f;
      orr[i] = playing ? self->right_[self->played_] : 0.0f;
      if (armed) ++self->played_;
      if (armed && self->recorded_ < self->rec_left_.size()) {
        self->rec_left_[self->recorded_] = il[i];
        self->rec_right_[self->recorded_] = ir[i];
        ++self->recorded_;
      }
    }
    self->played_frames_.store(self->played_, std::memory_order_release);
    if (armed && self->recorded_ >= self->rec_left_.size())
      self->done_.store(true, std::memory_order_release);
    return 0;
  }

  jack_client_t* client_ = nullptr;
  jack_port_t* out_[2]{};
  jack_port_t* in_[2]{};
  std::vector<float> left_, right_, rec_left_, rec_right_;
  std::size_t played_ = 0, recorded_ = 0;
  std::atomic<bool> armed_{false}, done_{false};
  std::atomic<std::size_t> played_frames_{0};  // played_, for other threads
};

}  // namespace periscope::testing
