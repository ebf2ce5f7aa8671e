# analysis: Periscope's own Excel/Matlab — log parsing, Ψ, τ, latency statistics, plotted report.
add_library(periscope_analysis STATIC
  src/csv_table.cpp
  src/trace.cpp
  src/log_readers.cpp
  src/interpolation.cpp
  src/alignment.cpp
  src/tracking_metrics.cpp
  src/delay.cpp
  src/latency_stats.cpp
  src/document.cpp
  src/gnuplot.cpp
  src/tracking_analysis.cpp
  src/mcap_input.cpp
  src/run_analysis.cpp
  src/report.cpp
  src/experiment_grid.cpp
)
add_library(periscope::analysis ALIAS periscope_analysis)
target_include_directories(periscope_analysis PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
periscope_internal_headers(analysis periscope_analysis)
# The experiment grid's settings name the virtual controller's protocol and MoveL zones
# (robotlink/robotlink_config.h, robotlink/movel_model.h).
target_link_libraries(periscope_analysis PUBLIC periscope::core periscope::robotlink
  PRIVATE spdlog::spdlog)
periscope_warnings(periscope_analysis)
