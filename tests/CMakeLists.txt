find_package(GTest REQUIRED)
set(BRUME_TEST_SOURCES
  core/parse_test.cpp
  volume/tree_test.cpp
  volume/real_files_test.cpp
  volume/vdb_log_test.cpp
  volume/handoff_test.cpp
  traverse/hdda_test.cpp
  render/integrator_test.cpp
  render/renderer_test.cpp
  render/scattering_test.cpp
  render/shadow_cache_test.cpp
  render/surfaces_test.cpp
  render/aov_test.cpp
  render/motion_test.cpp
  render/blackbody_test.cpp
  render/pathtrace_test.cpp
  render/emission_test.cpp
  render/layered_test.cpp
  render/numeric_test.cpp
  render/dense_scattering_test.cpp
  render/inscatter_test.cpp
  render/transfer_test.cpp
  render/dvr_methods_test.cpp
  render/iso_test.cpp
  render/reslice_test.cpp
  render/slice_window_test.cpp
  render/properties_test.cpp
  scene/scene_test.cpp
  scene/quality_test.cpp
  io/image_test.cpp)
add_executable(brume_tests ${BRUME_TEST_SOURCES})
# OpenEXR and libpng: io/image_test.cpp writes and reads files with the libraries themselves.
target_link_libraries(brume_tests PRIVATE brume_render GTest::gtest_main ${LOG4CPLUS_LIBRARY} PNG::PNG OpenEXR::OpenEXR Imath::Imath)
target_include_directories(brume_tests PRIVATE ${CMAKE_SOURCE_DIR}/src/volume ${CMAKE_SOURCE_DIR}/src/render)
target_compile_definitions(brume_tests PRIVATE
  BRUME_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
  BRUME_DOCS_DIR="${CMAKE_SOURCE_DIR}/docs"
  BRUME_SHARED_DATA="${CMAKE_SOURCE_DIR}/../shared/data/vdb"
  BRUME_SAMPLES_EXE="$<TARGET_FILE:brume_samples>"
  BRUME_EXE="$<TARGET_FILE:brume>"
  BRUME_SAMPLE_SCENE="${CMAKE_SOURCE_DIR}/samples/cloud.json")
add_dependencies(brume_tests brume brume_samples make_test_files)
include(GoogleTest)
gtest_discover_tests(brume_tests PROPERTIES TIMEOUT 300)

# The flat tree's layout as C++ and GLSL std430 see it (skips without glslang-tools, fails under CI).
add_executable(layout_offsets tools/layout_offsets.cpp)
target_include_directories(layout_offsets PRIVATE ${CMAKE_SOURCE_DIR}/include)
add_test(NAME layout_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/volume/layout_test.sh $<TARGET_FILE:layout_offsets>
                                  ${CMAKE_SOURCE_DIR}/include)
set_tests_properties(layout_test PROPERTIES SKIP_RETURN_CODE 77)

add_executable(make_test_files tools/make_test_files.cpp)
target_link_libraries(make_test_files PRIVATE brume_volume)
add_executable(make_bad_files tools/make_bad_files.cpp)
target_link_libraries(make_bad_files PRIVATE OpenVDB::openvdb)
add_test(NAME cli_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:brume> $<TARGET_FILE:brume_samples>
                               $<TARGET_FILE:make_test_files>)
set_tests_properties(cli_test PROPERTIES TIMEOUT 300)
# Tiles and merges (no scheduler), then the farm end to end on a single-node Slurm the test starts (skips
# without Slurm, fails under CI=true).
add_test(NAME merge_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/farm/merge_test.sh $<TARGET_FILE:brume> $<TARGET_FILE:brume_samples>
                                  $<TARGET_FILE:exr_diff> ${CMAKE_SOURCE_DIR}/samples/cloud_lit.json)
set_tests_properties(merge_test PROPERTIES TIMEOUT 300)
add_test(NAME farm_slurm_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/farm/farm_slurm_test.sh $<TARGET_FILE:brume> $<TARGET_FILE:brume_samples>
                                       $<TARGET_FILE:exr_diff>)
set_tests_properties(farm_slurm_test PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
add_test(NAME bench_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bench_test.sh $<TARGET_FILE:brume> $<TARGET_FILE:brume_samples>
                                  $<TARGET_FILE:exr_diff>)
set_tests_properties(bench_test PROPERTIES TIMEOUT 300)

# Benchmarking aids (not tests): image differences and the lookup micro-benchmark.
add_executable(exr_diff bench/exr_diff.cpp)
target_link_libraries(exr_diff PRIVATE brume_io)
add_executable(lookup_bench bench/lookup_bench.cpp)
target_link_libraries(lookup_bench PRIVATE brume_volume OpenVDB::openvdb)
add_executable(make_blob_field bench/make_blob_field.cpp)
target_link_libraries(make_blob_field PRIVATE OpenVDB::openvdb)

# Bad input, one ctest entry per case: make_bad_files writes the corrupt files once (a fixture), and
# bad_input.sh checks that brume refuses each with one line naming it, status 1, in bounded time, leaving
# nothing behind. Cases per compression (none, zip, blosc), then single files, scenes and outputs.
set(BAD_VDB_CASES_PER_KIND
  cut-magic cut-version cut-uuid cut-file-metadata cut-descriptor cut-grid-positions cut-grid-metadata
  cut-transform cut-topology cut-leaf-buffers cut-last-byte
  size-name-2e31 size-name-negative size-type-2e31 size-grid-count-2e31 size-grid-count-negative
  size-metadata-count-2e31 size-metadata-name-2e31 size-metadata-value-2e31 size-map-name-2e31
  offset-grid-past-end offset-grid-2e47 offset-grid-negative offset-block-past-end offset-end-past-end
  type-unknown type-mismatched type-unknown-map metadata-voxel-count metadata-bbox
  voxel-size-zero voxel-size-nan voxel-size-infinite spin-root-tiles)
set(BAD_VDB_CASES_COMPRESSED
  size-leaf-chunk-2e31 size-leaf-chunk-2e47 size-leaf-chunk-negative-2e31 size-leaf-chunk-negative-2e47
  size-leaf-chunk-negative-1)
set(BAD_CASES empty version-future zero-grids singular-transform non-affine-transform nan-background nonzero-background wrong-grid-type zero-filled
  random-bytes not-vdb flips output-missing-folder output-is-folder output-read-only-folder output-full-disk
  output-full-disk-png spin-root-children-none spin-stream-root-tiles spin-stream-second-grid)
foreach(kind none zip blosc)
  foreach(c ${BAD_VDB_CASES_PER_KIND})
    list(APPEND BAD_CASES ${c}-${kind})
  endforeach()
  if(NOT kind STREQUAL "none")
    foreach(c ${BAD_VDB_CASES_COMPRESSED})
      list(APPEND BAD_CASES ${c}-${kind})
    endforeach()
  endif()
endforeach()
set(BAD_DIR ${CMAKE_CURRENT_BINARY_DIR}/bad_input)
add_test(NAME bad_input.make_files COMMAND ${CMAKE_COMMAND} -E env bash -c
         "rm -rf '${BAD_DIR}' && mkdir -p '${BAD_DIR}' && '$<TARGET_FILE:make_bad_files>' '${BAD_DIR}' --flips 40 && cp '${CMAKE_CURRENT_SOURCE_DIR}'/data/bad_scenes/*.json '${BAD_DIR}'/")
set_tests_properties(bad_input.make_files PROPERTIES FIXTURES_SETUP bad_files)
file(GLOB BAD_SCENES RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}/data/bad_scenes ${CMAKE_CURRENT_SOURCE_DIR}/data/bad_scenes/*.json)
foreach(s ${BAD_SCENES})
  string(REPLACE ".json" "" name ${s})
  list(APPEND BAD_CASES ${name})
endforeach()
foreach(c ${BAD_CASES})
  add_test(NAME bad_input.${c} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bad_input.sh $<TARGET_FILE:brume>
                                       $<TARGET_FILE:exr_diff> ${BAD_DIR} ${c})
  set_tests_properties(bad_input.${c} PROPERTIES FIXTURES_REQUIRED bad_files TIMEOUT 600)
endforeach()

# A short bounded fuzz run of each libFuzzer target, when scripts/test has built them (build-fuzz/).
set(BRUME_FUZZ_DIR "" CACHE PATH "build folder of the libFuzzer targets (scripts/build-fuzz)")
if(BRUME_FUZZ_DIR)
  foreach(t vdb scene)
    add_test(NAME fuzz.${t} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/run_fuzz.sh ${t}
             ${BRUME_FUZZ_DIR}/tests/fuzz/fuzz_${t} 45 ${CMAKE_CURRENT_BINARY_DIR}/fuzz-${t}
             $<TARGET_FILE:brume> $<TARGET_FILE:make_bad_files> ${CMAKE_SOURCE_DIR})
    set_tests_properties(fuzz.${t} PROPERTIES TIMEOUT 300)
  endforeach()
elseif("$ENV{CI}" STREQUAL "true")
  message(FATAL_ERROR "CI=true: configure with -DBRUME_FUZZ_DIR=<build-fuzz> (scripts/test does) so the fuzz run is part of the suite")
endif()

# The converter: placement against each format's specification, round trips, meshes (convert_tests), and
# one ctest entry per bad input (convert_bad.sh on the files make_convert_files writes).
find_package(ZLIB REQUIRED)
add_executable(convert_tests convert/convert_test.cpp convert/readers_test.cpp convert/library_test.cpp volume/grid_types_test.cpp)
target_include_directories(convert_tests PRIVATE ${NIFTI_INCLUDE_DIR})
target_link_libraries(convert_tests PRIVATE brume_scene brume_convert brume_render brume_volume OpenVDB::openvdb TBB::tbb ZLIB::ZLIB GTest::gtest_main)
# Files written by VTK and pydicom for the scientific-format tests (skipped where the packages are
# missing, except under CI=true).
set(VTK_FILES_DIR ${CMAKE_CURRENT_BINARY_DIR}/vtk_files)
set(DICOM_FILES_DIR ${CMAKE_CURRENT_BINARY_DIR}/dicom_files)
target_compile_definitions(convert_tests PRIVATE BRUME_VTK_FILES="${VTK_FILES_DIR}" BRUME_DICOM_FILES="${DICOM_FILES_DIR}")
add_test(NAME formats.make_files COMMAND ${CMAKE_COMMAND} -E env bash -c
         "rm -rf '${VTK_FILES_DIR}' '${DICOM_FILES_DIR}'; /usr/bin/python3 '${CMAKE_CURRENT_SOURCE_DIR}/convert/vtk_files.py' '${VTK_FILES_DIR}' || echo 'no VTK files (python3-vtk9?)'; /usr/bin/python3 '${CMAKE_CURRENT_SOURCE_DIR}/convert/dicom_files.py' '${DICOM_FILES_DIR}' || echo 'no DICOM files (python3-pydicom?)'")
set_tests_properties(formats.make_files PROPERTIES FIXTURES_SETUP format_files)
gtest_discover_tests(convert_tests PROPERTIES TIMEOUT 300 FIXTURES_REQUIRED format_files)
add_executable(make_convert_files tools/make_convert_files.cpp)
target_include_directories(make_convert_files PRIVATE ${NIFTI_INCLUDE_DIR})
set(CONVERT_BAD_DIR ${CMAKE_CURRENT_BINARY_DIR}/convert_bad)
add_test(NAME convert_bad.make_files COMMAND ${CMAKE_COMMAND} -E env bash -c
         "rm -rf '${CONVERT_BAD_DIR}' && mkdir -p '${CONVERT_BAD_DIR}' && '$<TARGET_FILE:make_convert_files>' '${CONVERT_BAD_DIR}'")
set_tests_properties(convert_bad.make_files PROPERTIES FIXTURES_SETUP convert_files)
foreach(c nifti-truncated nifti-header-cut nifti-unknown-type nifti-4d nifti-nan nrrd-truncated nrrd-sizes-disagree
          nrrd-bad-header nrrd-declares-too-much mrc-truncated mrc-header-cut mrc-complex-mode mrc-random-bytes raw-size-mismatch
          mesh-no-triangles mesh-nan-vertex mesh-garbage mesh-empty nvdb-garbage nvdb-flipped unknown-extension missing-file
          output-folder-missing metaimage-truncated metaimage-declares-too-much metaimage-bad-type metaimage-missing-data
          vtk-truncated vtk-unstructured vti-truncated vti-lz4 vti-garbage cube-truncated cube-bad-number cube-bad-header slc-volume)
  add_test(NAME convert_bad.${c} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/convert_bad.sh $<TARGET_FILE:brume> ${CONVERT_BAD_DIR} ${c})
  set_tests_properties(convert_bad.${c} PROPERTIES FIXTURES_REQUIRED convert_files TIMEOUT 300)
endforeach()
add_test(NAME render_inputs COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/render_inputs.sh $<TARGET_FILE:brume> $<TARGET_FILE:exr_diff>
                                     ${CONVERT_BAD_DIR})
set_tests_properties(render_inputs PROPERTIES FIXTURES_REQUIRED convert_files TIMEOUT 300)
add_test(NAME convert_real COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/convert_real.sh $<TARGET_FILE:brume> $<TARGET_FILE:exr_diff>
                                    ${CMAKE_SOURCE_DIR}/../shared/data ${CMAKE_CURRENT_BINARY_DIR}/realdata)
set_tests_properties(convert_real PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77)

# docs/cli.md lists exactly the options each command's generated --help lists.
add_test(NAME cli_docs_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_docs_test.sh $<TARGET_FILE:brume> ${CMAKE_SOURCE_DIR}/docs/cli.md)

# The GPU path against the CPU on whatever device EGL finds (llvmpipe in CI; fails there without a context),
# and every shader variant the host builds compiled by glslangValidator.
add_executable(gpu_tests gpu/gpu_test.cpp)
target_link_libraries(gpu_tests PRIVATE brume_gpu brume_convert GTest::gtest_main ${LOG4CPLUS_LIBRARY})
target_compile_definitions(gpu_tests PRIVATE
  BRUME_SHARED_DATA="${CMAKE_SOURCE_DIR}/../shared/data/vdb"
  BRUME_SAMPLES_EXE="$<TARGET_FILE:brume_samples>")
add_dependencies(gpu_tests brume_samples)
gtest_discover_tests(gpu_tests PROPERTIES TIMEOUT 600)
add_test(NAME gpu_shaders_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/gpu/shaders_test.sh ${CMAKE_SOURCE_DIR}/src/gpu/raycast.comp
                                        ${CMAKE_SOURCE_DIR}/include)
set_tests_properties(gpu_shaders_test PROPERTIES SKIP_RETURN_CODE 77)
