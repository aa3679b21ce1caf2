cmake_minimum_required(VERSION 3.18)
project(brume VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# Debian ships FindOpenVDB.cmake outside the default module path.
list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB /usr/lib/cmake/OpenVDB)
find_package(OpenVDB REQUIRED)
find_package(TBB REQUIRED)
find_package(OpenEXR REQUIRED)
find_package(Imath REQUIRED)
find_package(glm REQUIRED)
find_package(PNG REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED CONFIG)
find_package(Threads REQUIRED)

add_compile_options(-Wall -Wextra -Wno-unused-parameter)

# A fuzzing build (clang only): everything is compiled with AddressSanitizer and UBSan and libFuzzer's
# coverage; tests/fuzz adds the targets. scripts/fuzz makes it in build-fuzz/.
option(BRUME_FUZZ "build the libFuzzer targets (needs clang)" OFF)
if(BRUME_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "BRUME_FUZZ needs clang: configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-fsanitize=address,undefined,fuzzer-no-link -g)
  add_link_options(-fsanitize=address,undefined)
endif()

# Only src/volume and src/io see OpenVDB or OpenEXR; the rest builds against our own headers.
add_library(brume_core STATIC
  src/core/progress.cpp
  src/core/parse.cpp
  src/core/sniff.cpp)
target_include_directories(brume_core PUBLIC include)
target_link_libraries(brume_core PUBLIC glm::glm)
target_compile_definitions(brume_core PUBLIC BRUME_VERSION="${PROJECT_VERSION}")

add_library(brume_volume STATIC
  src/volume/tree.cpp
  src/volume/load.cpp
  src/volume/builder.cpp
  src/volume/from_grid.cpp
  src/volume/isolate.cpp
  src/volume/handoff.cpp
  src/volume/vdb_layout.cpp
  src/volume/vdb_log.cpp
  src/volume/density_grid.cpp)
# log4cplus: OpenVDB logs through it; brume replaces its console appender (src/volume/vdb_log.cpp).
find_library(LOG4CPLUS_LIBRARY NAMES log4cplus REQUIRED)
target_link_libraries(brume_volume PUBLIC brume_core PRIVATE OpenVDB::openvdb TBB::tbb ${LOG4CPLUS_LIBRARY})

# The converter's readers: nifticlib (NIfTI), teem (NRRD), assimp (meshes), NanoVDB (header-only, with
# zlib and blosc for its codecs). Only src/convert sees them.
find_package(assimp REQUIRED)
find_package(ZLIB REQUIRED)
find_path(NIFTI_INCLUDE_DIR nifti/nifti2_io.h REQUIRED)
find_library(NIFTI2_LIBRARY nifti2 REQUIRED)
find_library(ZNZ_LIBRARY znz REQUIRED)
find_path(TEEM_INCLUDE_DIR teem/nrrd.h REQUIRED)
find_library(TEEM_LIBRARY teem PATHS /usr/lib REQUIRED)
find_library(BLOSC_LIBRARY blosc REQUIRED)
find_path(NANOVDB_INCLUDE_DIR nanovdb/NanoVDB.h REQUIRED)
# DICOM through GDCM (libgdcm-dev).
find_package(GDCM REQUIRED CONFIG PATHS /usr/lib/x86_64-linux-gnu/gdcm-3.0)
add_library(brume_convert STATIC
  src/convert/convert.cpp
  src/convert/scalars.cpp
  src/convert/read_nifti.cpp
  src/convert/read_nrrd.cpp
  src/convert/read_mrc.cpp
  src/convert/read_raw.cpp
  src/convert/read_metaimage.cpp
  src/convert/read_vtk.cpp
  src/convert/read_cube.cpp
  src/convert/read_dicom.cpp
  src/convert/read_mesh.cpp
  src/convert/winding.cpp)
target_include_directories(brume_convert PRIVATE src/volume ${NIFTI_INCLUDE_DIR} ${NIFTI_INCLUDE_DIR}/nifti ${TEEM_INCLUDE_DIR}
  ${NANOVDB_INCLUDE_DIR} ${GDCM_INCLUDE_DIRS})
target_link_libraries(brume_convert PUBLIC brume_core PRIVATE brume_volume OpenVDB::openvdb TBB::tbb assimp::assimp
  ${NIFTI2_LIBRARY} ${ZNZ_LIBRARY} ${TEEM_LIBRARY} ${BLOSC_LIBRARY} ZLIB::ZLIB gdcmMSFF)

add_library(brume_io STATIC
  src/io/image_write.cpp
  src/io/exr.cpp
  src/io/image_compare.cpp)
target_link_libraries(brume_io PUBLIC brume_core PRIVATE OpenEXR::OpenEXR Imath::Imath PNG::PNG)

add_library(brume_render STATIC
  src/scene/camera.cpp
  src/scene/scene.cpp
  src/scene/transfer.cpp
  src/scene/transfer_presets.cpp
  src/scene/quality.cpp
  src/render/integrator.cpp
  src/render/plan.cpp
  src/render/explain.cpp
  src/render/renderer.cpp
  src/render/frame_resources.cpp
  src/render/shadow_cache.cpp
  src/render/blackbody.cpp
  src/render/pathtrace.cpp
  src/render/profile.cpp
  src/render/medium.cpp
  src/render/grid_media.cpp
  src/render/layered.cpp
  src/render/mip.cpp
  src/render/preintegrate.cpp
  src/render/slices.cpp
  src/render/shading.cpp
  src/render/iso.cpp
  src/render/reslice.cpp
  src/render/aov.cpp
  src/render/surfaces.cpp
  src/render/mesh_shading.cpp
  src/render/motion.cpp
  # Last (and grid_media.cpp where the grid media were, beside medium.cpp), so that the kernels keep their
  # place in the link: moving them cost the lit default look 12% with identical object code
  # (docs/performance.md, "Code layout").
  src/scene/knobs.cpp
  src/scene/knob_table.cpp)
# Meshes in a scene are traced with Embree 3 (libembree-dev); only src/render/surfaces.cpp sees it.
find_package(embree 3 REQUIRED)
target_link_libraries(brume_render PUBLIC brume_volume brume_io TBB::tbb PRIVATE nlohmann_json::nlohmann_json embree)

# The GPU path (src/gpu): EGL and OpenGL through libepoxy; the shaders are built into the binary. Without
# libepoxy-dev brume builds without it and `--device gpu` says so (CI must have it).
find_package(PkgConfig REQUIRED)
pkg_check_modules(EPOXY IMPORTED_TARGET epoxy)
if(EPOXY_FOUND)
  set(embedded)
  foreach(pair "src/gpu/raycast.comp=raycast_comp.inc" "src/gpu/raycast_walk.glsl=raycast_walk_glsl.inc"
               "include/brume/volume/flat_layout.h=flat_layout_h.inc")
    string(REPLACE "=" ";" parts ${pair})
    list(GET parts 0 in)
    list(GET parts 1 out)
    add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/gpu/${out}
      COMMAND ${CMAKE_COMMAND} -DIN=${CMAKE_CURRENT_SOURCE_DIR}/${in} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/gpu/${out}
              -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed.cmake
      DEPENDS ${in} cmake/embed.cmake)
    list(APPEND embedded ${CMAKE_CURRENT_BINARY_DIR}/gpu/${out})
  endforeach()
  add_library(brume_gpu STATIC src/gpu/context.cpp src/gpu/raycaster.cpp ${embedded})
  target_include_directories(brume_gpu PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/gpu)
  target_link_libraries(brume_gpu PUBLIC brume_render PRIVATE PkgConfig::EPOXY)
else()
  if(DEFINED ENV{CI})
    message(FATAL_ERROR "libepoxy-dev is missing: CI tests the GPU path (scripts/install-deps installs it)")
  endif()
  message(WARNING "libepoxy-dev not found: building without the GPU path")
  add_library(brume_gpu STATIC src/gpu/none.cpp)
  target_link_libraries(brume_gpu PUBLIC brume_render)
endif()

# The library's front door (include/brume/brume.h): a scene loaded (grids, camera, defaults, plan) and its
# frames rendered, for the command line, the viewer and the Python module alike.
add_library(brume_scene STATIC
  src/scene/load_scene.cpp
  src/scene/frame.cpp
  src/scene/meshes.cpp
  src/scene/frames.cpp)
target_link_libraries(brume_scene PUBLIC brume_render brume_convert)

add_executable(brume apps/brume/main.cpp apps/brume/input_options.cpp apps/brume/render_cmd.cpp apps/brume/render_options.cpp apps/brume/sequence_file.cpp apps/brume/merge_cmd.cpp apps/brume/farm_cmd.cpp apps/brume/info_cmd.cpp apps/brume/bench_cmd.cpp
  apps/brume/frontier.cpp apps/brume/svg_plot.cpp apps/brume/convert_cmd.cpp apps/brume/slice_cmd.cpp apps/brume/render_json.cpp apps/brume/cli.cpp)
target_link_libraries(brume PRIVATE brume_scene brume_gpu nlohmann_json::nlohmann_json CLI11::CLI11)

add_executable(brume_samples samples/make_samples.cpp)
target_link_libraries(brume_samples PRIVATE brume_volume TBB::tbb)

if(BRUME_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
