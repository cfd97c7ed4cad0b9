find_package(GTest REQUIRED)
include(GoogleTest)

# The paper's reference data lives beside the repository (CI clones it next to shared/).
set(PATHOPT_REFERENCE_DIR "${PROJECT_SOURCE_DIR}/../shared/reference"
    CACHE PATH "Folder holding irb140_set1_targets.csv and paper_tables.json")
get_filename_component(_pathopt_reference_dir "${PATHOPT_REFERENCE_DIR}" ABSOLUTE)

add_library(pathopt_test_support STATIC support.cpp)
target_link_libraries(pathopt_test_support PUBLIC pathopt::pathopt GTest::gtest)
target_compile_definitions(pathopt_test_support PRIVATE PATHOPT_REFERENCE_DIR="${_pathopt_reference_dir}")
target_compile_options(pathopt_test_support PRIVATE -Wall -Wextra)

# One executable per area, one CTest case per test.
foreach(area robot fk spline tool_path paper bench)
  add_executable(test_${area} test_${area}.cpp)
  target_link_libraries(test_${area} PRIVATE pathopt_test_support GTest::gtest_main)
  target_compile_options(test_${area} PRIVATE -Wall -Wextra)
  gtest_discover_tests(test_${area} DISCOVERY_TIMEOUT 60)
endforeach()
