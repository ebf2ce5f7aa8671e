// analysis/gnuplot.h — the report's figures, drawn by Debian's gnuplot (package gnuplot-nox).
//
// Each figure is a data file plus a gnuplot script written next to the report; gnuplot runs as
// a child process (found on PATH, or $PERISCOPE_GNUPLOT) and writes an SVG or PNG. The scripts
// stay in the report folder, so a figure can be restyled and redrawn by hand.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "core/enum_names.h"
#include "core/result.h"

namespace periscope::analysis {

enum class PlotFormat { kSvg, kPng };
inline constexpr core::EnumNames<PlotFormat, 2> kPlotFormatNames{
    {{"svg", PlotFormat::kSvg}, {"png", PlotFormat::kPng}}};
std::string_view plotExtension(PlotFormat format);  // "svg" or "png"

// `set terminal ...` and `set output ...` for a figure of width × height pixels.
std::string terminalPreamble(PlotFormat format, int width_px, int height_px,
                             const std::filesystem::path& output);

// Writes `script` to `script_file` and runs `gnuplot script_file` with the script's folder as the
// working directory; its messages go to `script_file` + ".log". A relative `script_file` is
// resolved against the current directory first. Errors name the script and quote the log's last
// line.
core::Status runGnuplot(const std::filesystem::path& script_file, const std::string& script);

// Quotes a string for a gnuplot script ('...' with '' for a quote).
std::string gnuplotQuote(std::string_view text);

// Figure scripts (the data files' layouts are documented at each).
// Tracking data: t_s, then reference x y z roll pitch yaw, then follower x y z roll pitch yaw,
// then the error rotation's roll, pitch and yaw components and its geodesic angle (deg).
// `compared`: axes whose follower curve is drawn (the reference is drawn for all).
std::string trackingScript(std::string_view title, const std::string& data_file,
                           const std::string& reference_name, const std::string& follower_name,
                           const std::array<bool, 6>& compared);
// Same data: the position error reference − follower and the angle errors over time.
std::string errorScript(std::string_view title, const std::string& data_file,
                        const std::array<bool, 6>& compared);
// Histogram data: bin centre (ms), count; `bin_ms` wide.
std::string histogramScript(std::string_view title, const std::string& data_file, double bin_ms);
// CDF data, one file per curve: value (ms), fraction 0..1.
std::string cdfScript(std::string_view title, const std::vector<std::string>& data_files,
                      const std::vector<std::string>& names);

}  // namespace periscope::analysis
