# libFuzzer targets (BRUME_FUZZ=ON, clang). Run them with scripts/fuzz.
add_executable(fuzz_vdb fuzz_vdb.cpp)
target_link_libraries(fuzz_vdb PRIVATE brume_volume)
target_include_directories(fuzz_vdb PRIVATE ${CMAKE_SOURCE_DIR}/src/volume)
target_link_options(fuzz_vdb PRIVATE -fsanitize=fuzzer)
add_executable(fuzz_scene fuzz_scene.cpp ${CMAKE_SOURCE_DIR}/src/scene/scene.cpp ${CMAKE_SOURCE_DIR}/src/scene/camera.cpp
  ${CMAKE_SOURCE_DIR}/src/scene/transfer.cpp ${CMAKE_SOURCE_DIR}/src/scene/transfer_presets.cpp
  ${CMAKE_SOURCE_DIR}/src/scene/knobs.cpp ${CMAKE_SOURCE_DIR}/src/scene/knob_table.cpp)
target_link_libraries(fuzz_scene PRIVATE brume_core nlohmann_json::nlohmann_json)
target_link_options(fuzz_scene PRIVATE -fsanitize=fuzzer)
