find_package(GTest REQUIRED)
set(BRUME_TEST_SOURCES
  core/parse_test.cpp
  volume/tree_test.cpp
  volume/real_files_test.cpp
  traverse/hdda_test.cpp
  render/integrator_test.cpp
  render/renderer_test.cpp
  render/scattering_test.cpp
  render/blackbody_test.cpp
  render/pathtrace_test.cpp
  render/emission_test.cpp
  render/multi_test.cpp
  render/numeric_test.cpp
  scene/scene_test.cpp
  io/image_test.cpp)
add_executable(brume_tests ${BRUME_TEST_SOURCES})
target_link_libraries(brume_tests PRIVATE brume_render GTest::gtest_main)
target_compile_definitions(brume_tests PRIVATE
  BRUME_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
  BRUME_SHARED_DATA="${CMAKE_SOURCE_DIR}/../shared/data/vdb"
  BRUME_SAMPLES_EXE="$<TARGET_FILE:brume_samples>"
  BRUME_EXE="$<TARGET_FILE:brume>"
  BRUME_SAMPLE_SCENE="${CMAKE_SOURCE_DIR}/samples/cloud.json")
add_dependencies(brume_tests brume brume_samples make_test_files)
include(GoogleTest)
gtest_discover_tests(brume_tests PROPERTIES TIMEOUT 300)

add_executable(make_test_files tools/make_test_files.cpp)
target_link_libraries(make_test_files PRIVATE brume_volume)
add_test(NAME cli_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:brume> $<TARGET_FILE:brume_samples>
                               $<TARGET_FILE:make_test_files>)
set_tests_properties(cli_test PROPERTIES TIMEOUT 300)

# Benchmarking aids (not tests): image differences and the lookup micro-benchmark.
add_executable(exr_diff bench/exr_diff.cpp)
target_link_libraries(exr_diff PRIVATE brume_io)
add_executable(lookup_bench bench/lookup_bench.cpp)
target_link_libraries(lookup_bench PRIVATE brume_volume OpenVDB::openvdb)
