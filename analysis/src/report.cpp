// analysis/src/report.cpp — tables, figure data and the Markdown/HTML report.
#include "analysis/report.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>

namespace periscope::analysis {
namespace {

namespace fs = std::filesystem;

std::string slug(std::string_view text) {
  std::string out;
  for (char c : text) {
    if ((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9'))
      out += c;
    else if (c >= 'A' && c <= 'Z')
      out += static_cast<char>(c - 'A' + 'a');
    else if (!out.empty() && out.back() != '_')
      out += '_';
    if (out.size() >= 40) break;
  }
  while (!out.empty() && out.back() == '_') out.pop_back();
  return out.empty() ? "pair" : out;
}

core::Status writeText(const fs::path& file, const std::string& text) {
  std::ofstream out(file);
  out << text;
  if (!out) return core::Error{file.string() + ": cannot write"};
  return {};
}

// Why a pair has no τ: a run too short for its motion is the usual cause, and says so.
std::string noDelayExplanation(const TrackingResult& t) {
  double needed_s = std::numeric_limits<double>::infinity();
  for (std::size_t a = 0; a < kAxisCount; ++a)
    if (t.compared[a] && t.delay[a].needed_duration_s > 0.0)
      needed_s = std::min(needed_s, t.delay[a].needed_duration_s);
  if (std::isfinite(needed_s))
    return "no reliable delay on any axis — the run is too short: " +
           fixed(t.metrics.duration_s, 1) +
           " s of this motion holds too few independent samples for a significant correlation "
           "peak; a run of about " +
           fixed(std::ceil(needed_s), 0) +
           " s of similar motion is needed (see each axis's reason above).";
  return "no reliable delay on any axis — the signals do not correlate well enough (see each "
         "axis's reason above).";
}

std::string delayCell(const DelayEstimate& d) {
  if (!d.reliable) return "no reliable delay (" + d.reason + ")";
  return fixed(d.delay_s * 1e3, 1) + " ms";
}

void distributionRows(const std::vector<Distribution>& ds,
                      std::vector<std::vector<std::string>>& rows) {
  for (const Distribution& d : ds) {
    if (d.samples.empty()) {
      rows.push_back({d.name, "0", "", "", "", "", ""});
      continue;
    }
    rows.push_back({d.name, std::to_string(d.samples.size()), fixed(d.p50, 2), fixed(d.p95, 2),
                    fixed(d.p99, 2), fixed(d.max, 2), fixed(d.mean, 2)});
  }
}

constexpr std::size_t kMaxPlotRows = 6000;

const std::vector<std::string> kDistributionHeader = {"stage (ms)", "n",   "p50", "p95",
                                                      "p99",        "max", "mean"};

}  // namespace

std::string fixed(double value, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, value);
  return buf;
}

namespace {

// The figures drawn for the report, placed by the prefix of their file name under plots/.
struct Figures {
  const std::vector<std::string>& files;
  const std::vector<std::string>& captions;

  void place(Document& doc, std::string_view prefix) const {
    for (std::size_t i = 0; i < files.size(); ++i)
      if (files[i].rfind(std::string("plots/") + std::string(prefix), 0) == 0)
        doc.image(files[i], captions[i]);
  }
};

void trackingIntro(Document& doc) {
  doc.heading(2, "Tracking");
  doc.paragraph(
      "Ψ is the area between the reference and follower curves (trapezoidal rule on the "
      "reference's time stamps after linear interpolation, thesis eq. 3, 6, 7), in mm·s for "
      "positions and deg·s for angles; the total sums all six as the thesis did. τ is the "
      "follower's delay by normalised cross-correlation with parabolic sub-sample peak "
      "interpolation; PSR is the peak-to-sidelobe ratio of the correlation (its confidence) and "
      "N_eff the effective number of independent samples its significance is judged on. "
      "Positions and angles are in the HMD's axes (x right, y up, z back); yaw turns about the "
      "up axis first (positive: left), then pitch about the head's right axis (positive: up), "
      "then roll about its back axis. Angle RMS and max are those of the error rotation "
      "(follower⁻¹ · reference, in the head's axes) — its components about the up, right and "
      "back axes, and, in the rotation row, its geodesic angle — not differences of Euler "
      "angles.");
}

// The offsets removed before a pair was compared: fitted or given, and the orientation K.
void trackingOffsets(Document& doc, const TrackingResult& t) {
  std::string offsets = fixed(t.metrics.duration_s, 2) + " s compared over " +
                        std::to_string(t.reference.size()) + " reference samples. Offsets " +
                        (t.offsets_fitted ? "fitted (least squares)" : "given") + ": x " +
                        fixed(t.offsets[0], 1) + " mm, y " + fixed(t.offsets[1], 1) + " mm, z " +
                        fixed(t.offsets[2], 1) + " mm";
  if (!t.offsets_fitted)
    offsets += ", roll " + fixed(t.offsets[3], 2) + "°, pitch " + fixed(t.offsets[4], 2) +
               "°, yaw " + fixed(t.offsets[5], 2) + "°";
  doc.paragraph(offsets + ".");
  if (t.offsets_fitted) {
    const OperatorAnglesDeg k = operatorAnglesDeg(t.orientation_offset);
    doc.paragraph("Constant orientation offset K removed first (follower ≈ reference · K): yaw " +
                  fixed(k.yaw_deg, 2) + "°, pitch " + fixed(k.pitch_deg, 2) + "°, roll " +
                  fixed(k.roll_deg, 2) + "°.");
  }
}

// One row per axis, the geodesic rotation and the total (thesis eq. 10).
std::vector<std::vector<std::string>> trackingRows(const TrackingResult& t) {
  std::vector<std::vector<std::string>> rows;
  for (int a = 0; a < kAxisCount; ++a) {
    const auto i = static_cast<std::size_t>(a);
    const AxisError& e = t.metrics.axis[i];
    const DelayEstimate& d = t.delay[i];
    if (!t.compared[i]) {
      rows.push_back({std::string(axisName(a)), std::string(axisUnit(a)), "not logged", "", "", "",
                      "", "", ""});
      continue;
    }
    rows.push_back({std::string(axisName(a)), std::string(axisUnit(a)), fixed(e.psi, 2),
                    fixed(e.rms, 2), fixed(e.max_abs, 2), delayCell(d),
                    fixed(d.peak_correlation, 3), fixed(d.peak_to_sidelobe, 2),
                    fixed(d.effective_samples, 0)});
  }
  const bool any_angle = t.compared[3] || t.compared[4] || t.compared[5];
  if (any_angle)
    rows.push_back({"rotation (geodesic)", "deg", fixed(t.metrics.rotation.psi, 2),
                    fixed(t.metrics.rotation.rms, 2), fixed(t.metrics.rotation.max_abs, 2), "", "",
                    "", ""});
  rows.push_back({"total", "", fixed(t.metrics.psi_total, 2), "", "",
                  t.reliable_axes ? fixed(t.tau_sum_reliable_s * 1e3, 1) + " ms (eq. 10 sum of " +
                                        std::to_string(t.reliable_axes) + " reliable axes)"
                                  : "no reliable delay",
                  "", "", ""});
  return rows;
}

void trackingSection(Document& doc, const TrackingResult& t, std::size_t index,
                     const Figures& figures) {
  doc.heading(3, t.title);
  trackingOffsets(doc, t);
  doc.table({"axis", "unit", "Ψ (unit·s)", "RMS", "max", "τ", "peak r", "PSR", "N_eff"},
            trackingRows(t));
  if (t.reliable_axes)
    doc.paragraph("τ (median of the reliable axes): " + fixed(t.tau_median_reliable_s * 1e3, 1) +
                  " ms.");
  else
    doc.paragraph("τ: " + noDelayExplanation(t));
  figures.place(doc, "tracking_" + std::to_string(index) + "_");
}

// The sentences under the timing table: frame, capture and audio counts.
void timingSummaries(Document& doc, const AnalysisResults& results) {
  if (results.frames)
    doc.paragraph(std::to_string(results.frames->frame_count) + " frames displayed; " +
                  std::to_string(results.frames->late_frames) + " late (missed vsync); " +
                  std::to_string(results.frames->skipped_refreshes) +
                  " refreshes skipped (intervals over 1.5× the median frame time of " +
                  fixed(results.frames->median_frame_time_ms, 2) +
                  " ms). Motion-to-photon = "
                  "swap − pose sample; glass-to-glass = swap − capture.");
  if (results.capture)
    doc.paragraph(std::to_string(results.capture->frame_count) + " camera frames; " +
                  std::to_string(results.capture->dropped_in_mailbox) +
                  " dropped in the mailbox; " + std::to_string(results.capture->sequence_gaps) +
                  " sequence numbers missing.");
  if (!results.audio_rows) return;
  std::string audio = "Audio: " + std::to_string(results.audio_underruns) + " underruns, " +
                      std::to_string(results.audio_overruns) + " overruns. ";
  if (results.audio_latency)
    audio += "Audio latency (measured round trip through a loopback): p50 " +
             fixed(results.audio_latency->p50, 2) + " ms.";
  else
    audio +=
        "No measured audio latency in this run (measure one with `periscope audio "
        "--measure-latency`); the configured buffering is what the block sizes add up to, "
        "not a measurement.";
  doc.paragraph(audio);
}

void timingSection(Document& doc, const AnalysisResults& results, const Figures& figures) {
  if (!results.frames && !results.capture && !results.command_round_trip && !results.audio_rows)
    return;
  doc.heading(2, "Frame timing and latency");
  std::vector<std::vector<std::string>> rows;
  if (results.frames) distributionRows(results.frames->stages, rows);
  if (results.capture) distributionRows(results.capture->stages, rows);
  if (results.command_round_trip) distributionRows({*results.command_round_trip}, rows);
  if (results.audio_latency) distributionRows({*results.audio_latency}, rows);
  if (results.audio_buffering) distributionRows({*results.audio_buffering}, rows);
  doc.table(kDistributionHeader, rows);
  timingSummaries(doc, results);
  figures.place(doc, "frame_time");
  figures.place(doc, "latency_cdf");
}

}  // namespace

Document buildReportDocument(const AnalysisResults& results,
                             const std::vector<std::string>& figure_files,
                             const std::vector<std::string>& figure_captions) {
  Document doc;
  doc.heading(1, "Periscope run analysis");
  std::string sources;
  for (const auto& s : results.sources) sources += (sources.empty() ? "" : ", ") + s;
  doc.paragraph("Sources: " + sources + ".");
  for (const auto& warning : results.warnings) doc.paragraph("Warning: " + warning + ".");
  for (const auto& note : results.notes) doc.paragraph("Note: " + note + ".");
  const Figures figures{figure_files, figure_captions};
  if (!results.tracking.empty()) trackingIntro(doc);
  for (std::size_t p = 0; p < results.tracking.size(); ++p)
    trackingSection(doc, results.tracking[p], p, figures);
  timingSection(doc, results, figures);
  return doc;
}

namespace {

// One row per reference sample (thinned): both poses per axis and the rotation error.
std::string trackingPlotData(const TrackingResult& t) {
  std::string data =
      "# t_s ref_x ref_y ref_z ref_roll ref_pitch ref_yaw fol_x fol_y fol_z "
      "fol_roll fol_pitch fol_yaw err_roll err_pitch err_yaw err_rotation (mm, deg)\n";
  const double t0 = t.reference.time_s.empty() ? 0.0 : t.reference.time_s.front();
  char buf[64];
  // Long runs are thinned to about kMaxPlotRows rows so the figures stay small.
  const std::size_t stride = t.reference.size() / kMaxPlotRows + 1;
  for (std::size_t i = 0; i < t.reference.size(); i += stride) {
    std::snprintf(buf, sizeof buf, "%.6f", t.reference.time_s[i] - t0);
    data += buf;
    for (const PoseTrace* tr : {&t.reference, &t.follower})
      for (std::size_t a = 0; a < kAxisCount; ++a) {
        std::snprintf(buf, sizeof buf, " %.5g", tr->axis[a][i]);
        data += buf;
      }
    const auto& c = t.rotation_errors.component_deg[i];
    std::snprintf(buf, sizeof buf, " %.5g %.5g %.5g %.5g", c[0], c[1], c[2],
                  t.rotation_errors.angle_deg[i]);
    data += buf;
    data += "\n";
  }
  return data;
}

// Writes the whole report into `out_dir` (absolute, created here).
core::Result<WrittenReport> writeReportInto(const AnalysisResults& results, const fs::path& out_dir,
                                            PlotFormat format) {
  std::error_code ec;
  const fs::path plots = out_dir / "plots";
  fs::create_directories(plots, ec);
  if (ec) return core::Error{plots.string() + ": cannot create: " + ec.message()};
  const std::string ext(plotExtension(format));

  WrittenReport written;
  std::vector<std::string> files, captions;
  // Draws one figure: data already written; `script_body` follows the terminal preamble.
  auto draw = [&](const std::string& name, int w, int h, const std::string& script_body,
                  const std::string& caption) -> core::Status {
    const fs::path image = plots / (name + "." + ext);
    const std::string script = terminalPreamble(format, w, h, image.filename()) + script_body;
    if (auto st = runGnuplot(plots / (name + ".gp"), script); !st) return st;
    if (!fs::exists(image)) return core::Error{"gnuplot wrote no " + image.string()};
    written.plots.push_back(image);
    files.push_back("plots/" + name + "." + ext);
    captions.push_back(caption);
    return {};
  };

  for (std::size_t p = 0; p < results.tracking.size(); ++p) {
    const TrackingResult& t = results.tracking[p];
    const std::string base = "tracking_" + std::to_string(p) + "_" + slug(t.title);
    const std::string data = trackingPlotData(t);
    if (auto st = writeText(plots / (base + ".dat"), data); !st) return st.error();
    if (auto st = draw(
            base + "_axes", 1200, 1000,
            trackingScript(t.title, base + ".dat", "reference", "follower (aligned)", t.compared),
            t.title + ": reference and follower per axis");
        !st)
      return st.error();
    if (auto st = draw(base + "_error", 1200, 700,
                       errorScript(t.title + ": error", base + ".dat", t.compared),
                       t.title + ": error (reference − follower) over time");
        !st)
      return st.error();
  }

  if (results.frames) {
    const Distribution& ft = results.frames->stages[3];
    if (ft.samples.size() >= 2) {
      // Bins of 0.5 ms from 0 to the maximum.
      const double bin_ms = 0.5;
      const auto nbins = static_cast<std::size_t>(std::floor(ft.max / bin_ms)) + 1;
      std::vector<std::size_t> counts(nbins, 0);
      for (double v : ft.samples)
        counts[std::min(nbins - 1, static_cast<std::size_t>(std::max(0.0, v) / bin_ms))]++;
      std::string data = "# bin_centre_ms count\n";
      for (std::size_t b = 0; b < nbins; ++b)
        if (counts[b])
          data += fixed((static_cast<double>(b) + 0.5) * bin_ms, 3) + " " +
                  std::to_string(counts[b]) + "\n";
      if (auto st = writeText(plots / "frame_time.dat", data); !st) return st.error();
      if (auto st = draw("frame_time_histogram", 900, 500,
                         histogramScript("Frame time (swap to swap)", "frame_time.dat", bin_ms),
                         "Frame-time histogram");
          !st)
        return st.error();
    }
  }
  {
    std::vector<const Distribution*> cdfs;
    if (results.frames)
      for (std::size_t i = 4; i < results.frames->stages.size(); ++i)
        cdfs.push_back(&results.frames->stages[i]);
    if (results.command_round_trip) cdfs.push_back(&*results.command_round_trip);
    if (results.capture) cdfs.push_back(&results.capture->stages[0]);
    std::vector<std::string> data_files, names;
    for (const Distribution* d : cdfs) {
      if (d->samples.empty()) continue;
      const std::string file = "latency_cdf_" + slug(d->name) + ".dat";
      std::string data = "# value_ms fraction\n";
      const double n = static_cast<double>(d->samples.size());
      for (std::size_t i = 0; i < d->samples.size(); ++i)
        data += fixed(d->samples[i], 4) + " " + fixed(static_cast<double>(i + 1) / n, 6) + "\n";
      if (auto st = writeText(plots / file, data); !st) return st.error();
      data_files.push_back(file);
      names.push_back(d->name);
    }
    if (!data_files.empty())
      if (auto st = draw("latency_cdf", 900, 500, cdfScript("Latency CDFs", data_files, names),
                         "Latency distributions (cumulative)");
          !st)
        return st.error();
  }

  const Document doc = buildReportDocument(results, files, captions);
  written.markdown = out_dir / "report.md";
  written.html = out_dir / "report.html";
  if (auto st = writeText(written.markdown, doc.markdown()); !st) return st.error();
  if (auto st = writeText(written.html, doc.html("Periscope run analysis")); !st) return st.error();
  return written;
}

}  // namespace

core::Result<WrittenReport> writeReport(const AnalysisResults& results,
                                        const fs::path& out_dir_given, PlotFormat format) {
  // Resolved once: gnuplot runs inside plots/, where a relative path would mean something else.
  std::error_code ec;
  const fs::path out_dir = fs::absolute(out_dir_given, ec).lexically_normal();
  if (ec) return core::Error{out_dir_given.string() + ": cannot resolve: " + ec.message()};
  const bool existed = fs::exists(out_dir, ec);
  fs::create_directories(out_dir, ec);
  if (ec) return core::Error{out_dir.string() + ": cannot create: " + ec.message()};
  // Everything is written to a staging folder and moved into place only when all of it worked,
  // so a failure (no gnuplot, a full disk) leaves no half report and keeps an earlier one.
  const fs::path staging = out_dir / (".report-partial-" + std::to_string(::getpid()));
  fs::remove_all(staging, ec);
  auto discard = [&] {
    std::error_code ignore;
    fs::remove_all(staging, ignore);
    if (!existed) fs::remove(out_dir, ignore);  // only if empty: it was made for this report
  };
  auto staged = writeReportInto(results, staging, format);
  if (!staged) {
    discard();
    return staged.error();
  }
  fs::remove_all(out_dir / "plots", ec);
  if (!ec) fs::rename(staging / "plots", out_dir / "plots", ec);
  if (!ec) fs::rename(staging / "report.md", out_dir / "report.md", ec);
  if (!ec) fs::rename(staging / "report.html", out_dir / "report.html", ec);
  if (ec) {
    discard();
    return core::Error{out_dir.string() + ": cannot move the report into place: " + ec.message()};
  }
  fs::remove_all(staging, ec);
  WrittenReport written;
  written.markdown = out_dir / "report.md";
  written.html = out_dir / "report.html";
  for (const fs::path& p : staged->plots) written.plots.push_back(out_dir / "plots" / p.filename());
  return written;
}

}  // namespace periscope::analysis
