// analysis/src/gnuplot.cpp — figure scripts and the gnuplot child process.
#include "analysis/gnuplot.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include "analysis/trace.h"

extern char** environ;

namespace periscope::analysis {
namespace {

std::string lastLine(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return last;
}

}  // namespace

std::string_view plotExtension(PlotFormat format) {
  return format == PlotFormat::kSvg ? "svg" : "png";
}

std::string gnuplotQuote(std::string_view text) {
  std::string out = "'";
  for (char c : text) {
    if (c == '\'')
      out += "''";
    else
      out += c;
  }
  return out + "'";
}

std::string terminalPreamble(PlotFormat format, int width_px, int height_px,
                             const std::filesystem::path& output) {
  std::ostringstream s;
  if (format == PlotFormat::kSvg)
    s << "set terminal svg size " << width_px << "," << height_px
      << " dynamic noenhanced background 'white'\n";
  else
    s << "set terminal pngcairo size " << width_px << "," << height_px << " noenhanced\n";
  s << "set output " << gnuplotQuote(output.string()) << "\n";
  return s.str();
}

core::Status runGnuplot(const std::filesystem::path& script_file, const std::string& script) {
  {
    std::ofstream out(script_file);
    out << script;
    if (!out) return core::Error{script_file.string() + ": cannot write the gnuplot script"};
  }
  const std::filesystem::path log = script_file.string() + ".log";
  const char* env = std::getenv("PERISCOPE_GNUPLOT");
  const std::string program = env && *env ? env : "gnuplot";

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  const std::string dir =
      script_file.parent_path().empty() ? "." : script_file.parent_path().string();
  posix_spawn_file_actions_addchdir_np(&actions, dir.c_str());
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  const std::string script_arg = std::filesystem::absolute(script_file).string();
  std::vector<char*> argv = {const_cast<char*>(program.c_str()),
                             const_cast<char*>(script_arg.c_str()), nullptr};
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, program.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0)
    return core::Error{"cannot run '" + program + "' (" + std::strerror(rc) +
                       "): install gnuplot-nox (scripts/install-deps.sh)"};
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    return core::Error{"gnuplot failed on " + script_file.string() + ": " + lastLine(log)};
  return {};
}

std::string trackingScript(std::string_view title, const std::string& data_file,
                           const std::string& reference_name, const std::string& follower_name,
                           const std::array<bool, 6>& compared) {
  std::ostringstream s;
  s << "set multiplot layout 3,2 title " << gnuplotQuote(title) << "\n"
    << "set grid\nset key top right font ',9'\nset xlabel 'time (s)'\n";
  for (int a = 0; a < kAxisCount; ++a) {
    // Column order: axis-major on screen (x y z down the left, roll pitch yaw down the right).
    const int shown = (a % 2 == 0) ? a / 2 : 3 + a / 2;
    s << "set title " << gnuplotQuote(std::string(axisName(shown))) << "\n"
      << "set ylabel " << gnuplotQuote(std::string(axisUnit(shown))) << "\n"
      << "plot " << gnuplotQuote(data_file) << " using 1:" << (2 + shown)
      << " with lines lw 1.5 title " << gnuplotQuote(reference_name);
    if (compared[static_cast<std::size_t>(shown)])
      s << ", '' using 1:" << (8 + shown) << " with lines lw 1.5 title "
        << gnuplotQuote(follower_name);
    s << "\n";
  }
  s << "unset multiplot\n";
  return s.str();
}

std::string errorScript(std::string_view title, const std::string& data_file,
                        const std::array<bool, 6>& compared) {
  // One panel for positions and one for angles, each only if it has a compared axis.
  std::vector<std::pair<std::string, std::vector<int>>> panels;
  for (int group = 0; group < 2; ++group) {
    std::vector<int> axes;
    for (int a = 3 * group; a < 3 * group + 3; ++a)
      if (compared[static_cast<std::size_t>(a)]) axes.push_back(a);
    if (!axes.empty())
      panels.emplace_back(group == 0 ? "position error (mm)" : "angle error (deg)", axes);
  }
  std::ostringstream s;
  s << "set multiplot layout " << std::max<std::size_t>(1, panels.size()) << ",1 title "
    << gnuplotQuote(title) << "\n"
    << "set grid\nset key top right\nset xlabel 'time (s)'\n";
  for (const auto& [label, axes] : panels) {
    s << "set ylabel " << gnuplotQuote(label) << "\nplot ";
    for (std::size_t i = 0; i < axes.size(); ++i)
      s << (i ? ", " : "") << gnuplotQuote(data_file) << " using 1:($" << (2 + axes[i]) << "-$"
        << (8 + axes[i]) << ") with lines title " << gnuplotQuote(std::string(axisName(axes[i])));
    s << "\n";
  }
  s << "unset multiplot\n";
  return s.str();
}

std::string histogramScript(std::string_view title, const std::string& data_file, double bin_ms) {
  std::ostringstream s;
  s << "set title " << gnuplotQuote(title) << "\nset grid\nset key off\n"
    << "set xlabel 'frame time (ms)'\nset ylabel 'frames'\nset yrange [0:*]\nset style fill solid "
       "0.6\n"
    << "set boxwidth " << bin_ms << "\n"
    << "plot " << gnuplotQuote(data_file) << " using 1:2 with boxes\n";
  return s.str();
}

std::string cdfScript(std::string_view title, const std::vector<std::string>& data_files,
                      const std::vector<std::string>& names) {
  std::ostringstream s;
  s << "set title " << gnuplotQuote(title) << "\nset grid\nset key right center opaque\n"
    << "set xlabel 'latency (ms)'\nset ylabel 'fraction of samples'\nset yrange [0:1]\n"
    << "set offsets graph 0.02, graph 0.05, 0, 0\nplot ";
  for (std::size_t i = 0; i < data_files.size(); ++i)
    s << (i ? ", " : "") << gnuplotQuote(data_files[i]) << " using 1:2 with steps lw 1.5 title "
      << gnuplotQuote(i < names.size() ? names[i] : data_files[i]);
  s << "\n";
  return s.str();
}

}  // namespace periscope::analysis
