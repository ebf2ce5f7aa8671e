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
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <memory>
#include <string>
#include <thread>
#include <vector>

namespace periscope::testing {

class JackDummyServer {
 public:
  // Starts `jackd -n <name> -d dummy -r <rate> -p <period>` and waits until a client can join.
  explicit JackDummyServer(int period_frames = 64, int rate_hz = 48000) {
    static int counter = 0;
    name_ = "periscope_test_" + std::to_string(getpid()) + "_" + std::to_string(counter++);
    // Everything the child needs is built before fork(): other threads may hold malloc or stdio
    // locks, so between fork and exec the child only makes async-signal-safe calls.
    const std::string rate = std::to_string(rate_hz), period = std::to_string(period_frames);
    pid_ = fork();
    if (pid_ == 0) {
      // Quiet: jackd's banner and xrun notes would bury the test output.
      const int devnull = open("/dev/null", O_WRONLY);
      if (devnull >= 0) {
        dup2(devnull, STDOUT_FILENO);
        dup2(devnull, STDERR_FILENO);
      }
      execlp("jackd", "jackd", "-n", name_.c_str(), "-d", "dummy", "-r", rate.c_str(), "-p",
             period.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
    setenv("JACK_DEFAULT_SERVER", name_.c_str(), 1);
    for (int i = 0; i < 200 && !ready_; ++i) {  // up to 20 s on a loaded machine
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return;
      }
      jack_status_t st{};
      if (jack_client_t* c = jack_client_open("probe", JackNoStartServer, &st)) {
        jack_client_close(c);
        ready_ = true;
      } else {
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
      }
    }
  }
  ~JackDummyServer() { stop(); }
  void stop() {
    if (pid_ <= 0) return;
    kill(pid_, SIGTERM);
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
  }
  bool ready() const { return ready_ && pid_ > 0; }
  const std::string& name() const { return name_; }

 private:
  std::string name_;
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
};

}  // namespace periscope::testing
