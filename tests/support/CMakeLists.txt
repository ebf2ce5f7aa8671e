# tests/support: code the test programs and the benchmarks share that is not part of any product
# library. Added from the root whenever tests or benchmarks are built, so bench/ has it without
# the test suites.
add_library(periscope_test_support STATIC
  udp_impairment_proxy.cpp
)
add_library(periscope::test_support ALIAS periscope_test_support)
# Included as "support/<file>.h", from tests/ (where the test support headers live).
target_include_directories(periscope_test_support PUBLIC ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(periscope_test_support PUBLIC periscope::core PRIVATE Threads::Threads)
periscope_warnings(periscope_test_support)
