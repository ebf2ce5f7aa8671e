// bench/bench_startup.cpp — start-up time: `periscope --version` against `ffmpeg -version`,
// run pair by pair so both see the same machine load at the same moment.
//
// Each iteration starts both programs once (the order alternates), output to /dev/null, and
// times fork to exit. Counters: the medians of both, the median of the per-pair ratio
// periscope / ffmpeg, and goal_ratio_max = 1 (periscope no slower than ffmpeg).
#include <benchmark/benchmark.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <string>
#include <vector>

extern char** environ;

namespace {

// Wall milliseconds from spawn to exit, or a negative value if the program did not run cleanly.
double runOnceMs(const std::vector<std::string>& argv) {
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  const auto start = std::chrono::steady_clock::now();
  pid_t pid = -1;
  const int e = posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (e != 0) return -1;
  int status = 0;
  if (waitpid(pid, &status, 0) != pid || !WIFEXITED(status) || WEXITSTATUS(status) != 0) return -1;
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

void BM_VersionAgainstFfmpeg(benchmark::State& state) {
  const char* exe = std::getenv("PERISCOPE_EXE");
  const std::string periscope = exe ? exe : PERISCOPE_EXE;
  if (runOnceMs({"ffmpeg", "-version"}) < 0) {
    state.SkipWithError("ffmpeg is not installed (scripts/install-deps.sh installs it)");
    return;
  }
  if (runOnceMs({periscope, "--version"}) < 0) {
    state.SkipWithError("periscope --version did not run");
    return;
  }
  std::vector<double> p_ms, f_ms, ratio;
  bool periscope_first = true;
  for (auto _ : state) {
    double p = 0, f = 0;
    if (periscope_first) {
      p = runOnceMs({periscope, "--version"});
      f = runOnceMs({"ffmpeg", "-version"});
    } else {
      f = runOnceMs({"ffmpeg", "-version"});
      p = runOnceMs({periscope, "--version"});
    }
    periscope_first = !periscope_first;
    if (p < 0 || f <= 0) {
      state.SkipWithError("a run failed");
      return;
    }
    p_ms.push_back(p);
    f_ms.push_back(f);
    ratio.push_back(p / f);
  }
  state.counters["periscope_version_ms_p50"] = median(p_ms);
  state.counters["ffmpeg_version_ms_p50"] = median(f_ms);
  state.counters["ratio_p50"] = median(ratio);
  state.counters["goal_ratio_max"] = 1.0;
  state.counters["pairs"] = static_cast<double>(ratio.size());
}
BENCHMARK(BM_VersionAgainstFfmpeg)->Iterations(40)->Unit(benchmark::kMillisecond);

}  // namespace
