// analysis/report.h — the analysis as report.md and report.html with gnuplot figures beside them.
//
// Layout of `out_dir`: report.md, report.html, plots/<figure>.<svg|png>, and plots/<figure>.dat
// and .gp (the data and the gnuplot script that drew it). Figures: head vs robot per axis and
// the error over time for each pair, the frame-time histogram, and latency CDFs.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "analysis/document.h"
#include "analysis/gnuplot.h"
#include "analysis/run_analysis.h"
#include "core/result.h"

namespace periscope::analysis {

struct WrittenReport {
  std::filesystem::path markdown;
  std::filesystem::path html;
  std::vector<std::filesystem::path> plots;
};

// The report's text (tables and figure references), without writing anything.
Document buildReportDocument(const AnalysisResults& results,
                             const std::vector<std::string>& figure_files,
                             const std::vector<std::string>& figure_captions);

// Writes the data files, runs gnuplot for each figure and writes both reports. Errors name the
// file that could not be written or the figure gnuplot failed on.
core::Result<WrittenReport> writeReport(const AnalysisResults& results,
                                        const std::filesystem::path& out_dir,
                                        PlotFormat format = PlotFormat::kSvg);

// "12.34" style fixed formatting used throughout the report.
std::string fixed(double value, int decimals);

}  // namespace periscope::analysis
