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
  return core::enumName(kPlotFormatNames, format);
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

core::Status runGnuplot(const std::filesystem::path& script_file_in, const std::string& script) {
  // Resolved once, before the child changes directory: every path handed to it is absolute.
  std::error_code ec;
  const std::filesystem::path script_file = std::filesystem::absolute(script_file_in, ec);
  if (ec) return core::Error{script_file_in.string() + ": cannot resolve: " + ec.message()};
  {
    std::ofstream out(script_file);
    out << script;
    if (!out) return core::Error{script_file.string() + ": cannot write the gnuplot script"};
  }
  const std::string log = script_file.string() + ".log";
  const char* env = std::getenv("PERISCOPE_GNUPLOT");
  const std::string program = env && *env ? env : "gnuplot";

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  const std::string dir = script_file.parent_path().string();
  posix_spawn_file_actions_addchdir_np(&actions, dir.c_str());
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  const std::string script_arg = script_file.string();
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
  // One panel for positions (reference − follower) and one for the error rotation's components
  // and its geodesic angle (columns 14–17), each only if it has a compared axis.
  std::ostringstream s;
  const bool positions = compared[0] || compared[1] || compared[2];
  const bool angles = compared[3] || compared[4] || compared[5];
  s << "set multiplot layout " << ((positions && angles) ? 2 : 1) << ",1 title "
    << gnuplotQuote(title) << "\n"
    << "set grid\nset key top right\nset xlabel 'time (s)'\n";
  if (positions) {
    s << "set ylabel 'position error (mm)'\nplot ";
    bool first = true;
    for (int a = 0; a < 3; ++a) {
      if (!compared[static_cast<std::size_t>(a)]) continue;
      s << (first ? "" : ", ") << gnuplotQuote(data_file) << " using 1:($" << (2 + a) << "-$"
        << (8 + a) << ") with lines title " << gnuplotQuote(std::string(axisName(a)));
      first = false;
    }
    s << "\n";
  }
  if (angles) {
    s << "set ylabel 'angle error (deg)'\nplot ";
    for (int a = 3; a < kAxisCount; ++a)
      if (compared[static_cast<std::size_t>(a)])
        s << gnuplotQuote(data_file) << " using 1:" << (11 + a) << " with lines title "
          << gnuplotQuote(std::string(axisName(a))) << ", ";
    s << gnuplotQuote(data_file) << " using 1:17 with lines lw 1.5 title 'rotation (geodesic)'\n";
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
