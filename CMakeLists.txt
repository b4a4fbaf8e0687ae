cmake_minimum_required(VERSION 3.16)
# C is needed: PCL's io component pulls in VTK, whose MPI target needs the C language.
project(graspability VERSION 0.1.0 LANGUAGES C CXX)

include(GNUInstallDirs)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(GRASPABILITY_BUILD_TESTS "Build the unit tests" ON)
option(GRASPABILITY_BUILD_APPS "Build the graspability command-line tool" ON)
option(GRASPABILITY_BUILD_BENCHMARKS "Build the Google Benchmark micro-benchmarks" OFF)
option(GRASPABILITY_BUILD_FUZZERS "Build the libFuzzer targets in fuzz/ (clang only)" OFF)
option(GRASPABILITY_BUILD_PYTHON
       "Build the graspability Python module (python/; needs pybind11, Python 3 and NumPy)" ON)
# Shared by default: the private dependencies (yaml-cpp, FFTW, nlohmann_json)
# then stay out of consumers' link lines. Static builds work too; the package
# config then finds those dependencies for the consumer.
option(BUILD_SHARED_LIBS "Build graspability and graspability_io as shared libraries" ON)
set(GRASPABILITY_SANITIZE "" CACHE STRING
    "Comma-separated sanitizers for every target, e.g. address,undefined (empty: none)")

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

find_package(PCL 1.12 REQUIRED COMPONENTS common io kdtree search sample_consensus)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3F REQUIRED IMPORTED_TARGET fftw3f)

# BLIS, serial flavour (no threads of its own: the evaluator runs one product
# per worker thread), multiplies the eigen engine's matrices with kernels it
# picks at run time for the CPU (Haswell, Zen, Skylake-X, ...). The engine calls
# its native API (bli_sgemm), so a BLAS that another library of the process
# loads (OpenCV and NumPy load OpenBLAS's cblas_sgemm) cannot stand in for it.
# Not OpenBLAS: Debian 12's serial OpenBLAS is built without USE_LOCKING, and
# concurrent sgemm calls into it return wrong products now and then (measured:
# test EigenEngine.ConcurrentBatchesEqualSequentialOnes). Without BLIS the
# engine falls back to Eigen's own product (baseline SSE2 code).
option(GRASPABILITY_WITH_BLIS "Use BLIS (serial) for the eigen engine's matrix products" ON)
if(GRASPABILITY_WITH_BLIS)
  set(_blis_hint ${CMAKE_LIBRARY_ARCHITECTURE}/blis-serial)
  find_path(GRASPABILITY_BLIS_INCLUDE_DIR blis.h
            PATHS /usr/include/${_blis_hint} /usr/include/blis /usr/local/include/blis
            NO_DEFAULT_PATH)
  find_library(GRASPABILITY_BLIS_LIBRARY blis
               PATHS /usr/lib/${_blis_hint} /usr/local/lib NO_DEFAULT_PATH)
  if(NOT GRASPABILITY_BLIS_INCLUDE_DIR OR NOT GRASPABILITY_BLIS_LIBRARY)
    message(WARNING "graspability: serial BLIS not found (Debian: apt-get install "
                    "libblis-serial-dev, or run scripts/install-deps.sh); building the "
                    "eigen engine with Eigen's own (slower) matrix product")
    set(GRASPABILITY_WITH_BLIS OFF)
  else()
    message(STATUS "graspability: BLIS ${GRASPABILITY_BLIS_LIBRARY}")
  endif()
endif()

set(GRASPABILITY_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor)

# Sanitizers and fuzzing instrumentation for every target below (see cmake/Sanitizers.cmake).
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(Sanitizers)

# The installed CLI finds the installed shared libraries next to it.
if(NOT DEFINED CMAKE_INSTALL_RPATH)
  set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
endif()

# Settings every library target of the project shares: the private headers of
# src/ (detail/, per-stage helpers), the warnings, PIC and the version.
function(graspability_library_defaults target)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_compile_options(${target} PRIVATE ${GRASPABILITY_WARNINGS})
  # No fused multiply-add: the same floats whatever the target CPU (src/detail/simd.h).
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE -ffp-contract=off)
  endif()
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON
    VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
endfunction()

# ---------------------------------------------------------------------------
# Core library: everything from the hand model to ranked 3D grasps.
# It links PCL's common/kdtree/search (and compiles sample_consensus's RANSAC
# from its headers) but not pcl_io: no VTK in its users' builds.
set(GRASPABILITY_CORE_SOURCES
  src/graspability_estimation.cpp
  src/estimation_core.cpp
  src/method.cpp
  src/pipeline.cpp
  src/detail/thread_pool.cpp
  src/hand/hand_model.cpp
  src/hand/hand_yaml.cpp
  src/hand/hand_lookup.cpp
  src/templates/template_bank.cpp
  src/eigen/eigen_bank.cpp
  src/eigen/eigenfunction.cpp
  src/eigen/eigen_engine.cpp
  src/scene/height_map.cpp
  src/scene/height_map_projection.cpp
  src/scene/shadow_ceiling.cpp
  src/scene/container.cpp
  src/scene/map_coverage.cpp
  src/scene/scene.cpp
  src/scene/workspace.cpp
  src/search/level_masks.cpp
  src/search/response_engine.cpp
  src/search/evaluator.cpp
  src/search/template_engine.cpp
  src/search/fft_engine.cpp
  src/search/box_engine.cpp
  src/search/box_graspable.cpp
  src/search/box_kernels.cpp
  src/search/fft_correlator.cpp
  src/search/refine.cpp
  src/search/work_budget.cpp
  src/ranking/grasp.cpp
  src/ranking/grasp_verifier.cpp
  src/ranking/metrics.cpp
  src/ranking/rank.cpp
  # File writing and reading without PCL (atomic outputs, bounded inputs): in the
  # core because the bank and hand loaders use them; graspability_io uses them too.
  src/io/atomic_file.cpp
  src/io/input_file.cpp)
# graspability/version.h: GRASPABILITY_VERSION "x.y.z" and _MAJOR/_MINOR/_PATCH
# from project(VERSION); installed with the headers.
configure_file(cmake/version.h.in ${CMAKE_CURRENT_BINARY_DIR}/include/graspability/version.h @ONLY)
add_library(graspability ${GRASPABILITY_CORE_SOURCES})
add_library(graspability::graspability ALIAS graspability)
target_include_directories(graspability PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
graspability_library_defaults(graspability)
# PCL's include directories and definitions come with its component targets
# (pcl_common, ...); no ${PCL_DEFINITIONS} or ${PCL_INCLUDE_DIRS} of our own:
# PUBLIC they would be exported into the installed targets (DISABLE_PCAP,
# DISABLE_PNG, the absolute paths of VTK's headers) and reach every consumer.
# The version header generated below (graspability/version.h).
target_include_directories(graspability PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>)
# No pcl_segmentation (it pulls pcl_features, pcl_2d and VTK, and its
# relocations alone cost about 0.15 s at every process start): the 3D check's
# polygon test is OpenCV's. The headers compile pcl_sample_consensus's RANSAC
# and plane model from PCL's impl/ headers: no libpcl_sample_consensus either.
target_link_libraries(graspability
  PUBLIC Eigen3::Eigen opencv_core opencv_imgproc
         pcl_common pcl_kdtree pcl_search
  PRIVATE yaml-cpp PkgConfig::FFTW3F Threads::Threads)
# PCL's RANSAC, compiled into the core from its headers, stays local to it
# (cmake/graspability_core.map).
if(BUILD_SHARED_LIBS)
  target_link_options(graspability PRIVATE
    "LINKER:--version-script=${CMAKE_CURRENT_SOURCE_DIR}/cmake/graspability_core.map")
  set_property(TARGET graspability APPEND PROPERTY LINK_DEPENDS
    "${CMAKE_CURRENT_SOURCE_DIR}/cmake/graspability_core.map")
endif()
# Hands by name (hand/hand_lookup.h): the shipped hands' folder relative to the
# installed library, and the source tree's hands/ for the build tree.
file(RELATIVE_PATH _graspability_lib_to_hands "/${CMAKE_INSTALL_LIBDIR}"
     "/${CMAKE_INSTALL_DATADIR}/graspability/hands")
set_source_files_properties(src/hand/hand_lookup.cpp PROPERTIES COMPILE_DEFINITIONS
  "GRASPABILITY_LIB_TO_HANDS_DIR=\"${_graspability_lib_to_hands}\";GRASPABILITY_SOURCE_HANDS_DIR=\"${CMAKE_CURRENT_SOURCE_DIR}/hands\"")
target_link_libraries(graspability PRIVATE ${CMAKE_DL_LIBS})
if(GRASPABILITY_WITH_BLIS)
  target_include_directories(graspability SYSTEM PRIVATE ${GRASPABILITY_BLIS_INCLUDE_DIR})
  target_link_libraries(graspability PRIVATE ${GRASPABILITY_BLIS_LIBRARY})
  target_compile_definitions(graspability PRIVATE GRASPABILITY_HAVE_BLIS=1)
endif()

# I/O library: PCD and depth images in, JSON, PNG, PLY and PCD out (through
# the two plugins below for pcl_io and imgcodecs).
set(GRASPABILITY_IO_SOURCES
  src/io/intrinsics.cpp
  src/io/npy.cpp
  src/io/image_header.cpp
  src/io/depth_image.cpp
  src/io/pcd.cpp
  src/io/cloud_input.cpp
  src/io/json.cpp
  src/io/mask.cpp
  src/io/pose.cpp
  src/io/overlay.cpp
  src/io/camera_view.cpp
  src/io/plugin.cpp
  src/io/image_codecs.cpp
  src/io/pcl_io_codecs.cpp
  # `graspability eval`: manifests, ground-truth masks, hit counting and reports.
  src/eval/manifest.cpp
  src/eval/report.cpp)
add_library(graspability_io ${GRASPABILITY_IO_SOURCES})
add_library(graspability::io ALIAS graspability_io)
graspability_library_defaults(graspability_io)
target_link_libraries(graspability_io
  PUBLIC graspability
  PRIVATE nlohmann_json::nlohmann_json yaml-cpp ${CMAKE_DL_LIBS})
set_target_properties(graspability_io PROPERTIES EXPORT_NAME io)
# OpenCV's imgcodecs (PNG/TIFF) pulls in ~140 shared libraries (GDAL, GDCM,
# ...), 75 % of the process start, and pcl_io (PCD, PLY) ~60 more (VTK,
# OpenNI, ...), 35 ms of the 55 ms left: a shared graspability_io opens each
# through a plugin on its first use (src/io/plugin.h, image_codecs.h,
# pcl_io_codecs.h), and the plugins sit next to libgraspability_io in the
# build and install folders. Their file names carry the version, and each
# answers with graspability's version and OpenCV's or PCL's it was built with
# before it is used. A static graspability_io (BUILD_SHARED_LIBS=OFF) links
# imgcodecs and pcl_io directly: there is no library folder to find a plugin in.
if(BUILD_SHARED_LIBS)
  add_library(graspability_imgcodecs MODULE src/io/imgcodecs_plugin.cpp)
  target_link_libraries(graspability_imgcodecs PRIVATE opencv_core opencv_imgcodecs)
  add_library(graspability_pcl_io MODULE src/io/pcl_io_plugin.cpp)
  target_link_libraries(graspability_pcl_io PRIVATE pcl_io)
  foreach(plugin graspability_imgcodecs graspability_pcl_io)
    target_compile_options(${plugin} PRIVATE ${GRASPABILITY_WARNINGS})
    target_include_directories(${plugin} PRIVATE ${PROJECT_BINARY_DIR}/include ${PROJECT_SOURCE_DIR}/src)
    set_target_properties(${plugin} PROPERTIES CXX_VISIBILITY_PRESET hidden
      OUTPUT_NAME "${plugin}-${PROJECT_VERSION}")
    add_dependencies(graspability_io ${plugin})
  endforeach()
  target_compile_definitions(graspability_io PRIVATE
    GRASPABILITY_IMGCODECS_PLUGIN="$<TARGET_FILE_NAME:graspability_imgcodecs>"
    GRASPABILITY_PCL_IO_PLUGIN="$<TARGET_FILE_NAME:graspability_pcl_io>")
else()
  target_sources(graspability_io PRIVATE src/io/pcl_io_plugin.cpp)
  target_link_libraries(graspability_io PUBLIC opencv_imgcodecs pcl_io)
  target_compile_definitions(graspability_io PRIVATE GRASPABILITY_IMGCODECS_DIRECT=1
    GRASPABILITY_PCL_IO_DIRECT=1)
endif()

# Synthetic scenes with known answers (tests, `graspability synth`, examples):
# an optional installed library, not part of the core.
add_library(graspability_synthetic src/synthetic/synthetic.cpp)
add_library(graspability::synthetic ALIAS graspability_synthetic)
graspability_library_defaults(graspability_synthetic)
target_link_libraries(graspability_synthetic PUBLIC graspability)
set_target_properties(graspability_synthetic PROPERTIES EXPORT_NAME synthetic)

# The experiment harness of `graspability bench` (reads /proc/cpuinfo, writes
# Markdown/CSV): linked by the CLI and the tests, not installed.
add_library(graspability_bench STATIC src/bench/bench.cpp)
graspability_library_defaults(graspability_bench)
target_link_libraries(graspability_bench PUBLIC graspability)

# The estimator set-up of `graspability detect` (detect/detect_settings.h) and its
# option table (detect/detect_options.h),
# shared by the CLI and the Python module so both run the same search; not installed.
add_library(graspability_detect_settings STATIC src/detect/detect_settings.cpp
  src/detect/detect_options.cpp)
graspability_library_defaults(graspability_detect_settings)
target_include_directories(graspability_detect_settings PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(graspability_detect_settings PUBLIC graspability_io)

# The detection runs of `graspability eval` (eval/eval_run.h): a manifest's
# captures detected with the detect settings; linked by the CLI and the tests.
add_library(graspability_eval STATIC src/eval/eval_run.cpp)
graspability_library_defaults(graspability_eval)
target_link_libraries(graspability_eval PUBLIC graspability_detect_settings)

if(GRASPABILITY_BUILD_APPS)
  find_package(CLI11 REQUIRED)
  set(GRASPABILITY_APP_SOURCES apps/main.cpp apps/cmd_bank.cpp apps/cmd_bench.cpp apps/cmd_detect.cpp
      apps/cmd_eval.cpp apps/cmd_synth.cpp apps/hand_lookup.cpp)
  add_executable(graspability_cli ${GRASPABILITY_APP_SOURCES})
  set_target_properties(graspability_cli PROPERTIES OUTPUT_NAME graspability)
  # The CLI shares the private one-line helpers of src/detail (angles, number formatting).
  target_include_directories(graspability_cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_compile_options(graspability_cli PRIVATE ${GRASPABILITY_WARNINGS})
  # `graspability --version` prints GRASPABILITY_VERSION of the generated graspability/version.h.
  target_link_libraries(graspability_cli PRIVATE graspability_io graspability_bench graspability_synthetic
    graspability_detect_settings graspability_eval CLI11::CLI11 nlohmann_json::nlohmann_json)
  graspability_add_sanitizer_defaults(graspability_cli)
endif()

if(GRASPABILITY_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# Python bindings: the `graspability` module (python/), on when pybind11, the
# interpreter with its development files and NumPy are found. Debian's
# /usr/bin/python3 by default (python3-numpy, python3-pytest: see
# scripts/install-deps.sh); -DPython3_EXECUTABLE=... picks another one.
if(GRASPABILITY_BUILD_PYTHON AND NOT GRASPABILITY_SANITIZE STREQUAL "")
  # An instrumented module cannot be loaded by an uninstrumented interpreter.
  message(STATUS "graspability: Python module skipped in the sanitizer build")
  set(GRASPABILITY_BUILD_PYTHON OFF)
endif()
if(GRASPABILITY_BUILD_PYTHON)
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter of the graspability module")
  endif()
  find_package(Python3 COMPONENTS Interpreter Development.Module NumPy)
  if(Python3_FOUND)
    find_package(pybind11 CONFIG)
  endif()
  if(NOT Python3_FOUND OR NOT pybind11_FOUND)
    message(WARNING "graspability: Python module skipped: needs Python 3 with its development "
                    "files and NumPy, and pybind11 (Debian: apt-get install python3-dev "
                    "python3-numpy pybind11-dev, or run scripts/install-deps.sh)")
    set(GRASPABILITY_BUILD_PYTHON OFF)
  else()
    message(STATUS "graspability: Python module for ${Python3_EXECUTABLE} (${Python3_VERSION}, "
                   "NumPy ${Python3_NumPy_VERSION}, pybind11 ${pybind11_VERSION})")
    add_subdirectory(python)  # after tests/: its pytest run is a CTest test too
  endif()
endif()

if(GRASPABILITY_BUILD_BENCHMARKS)
  add_subdirectory(tests/benchmarks)
endif()

if(GRASPABILITY_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

# ---------------------------------------------------------------------------
# Install and export.
include(CMakePackageConfigHelpers)
# bench/: the harness of the CLI, not installed.
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} PATTERN bench EXCLUDE)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/include/graspability/version.h
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/graspability)
install(FILES LICENSE DESTINATION ${CMAKE_INSTALL_DOCDIR})
# Two export sets: the core (and the synthetic scenes, which need nothing more)
# and the io component, so that the package config looks for the io
# component's dependencies (of a static build: pcl_io, VTK, opencv_imgcodecs)
# only for find_package(graspability COMPONENTS io).
install(TARGETS graspability graspability_synthetic EXPORT graspabilityTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS graspability_io EXPORT graspabilityIoTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# Not exported: opened by libgraspability_io from its own folder.
if(TARGET graspability_imgcodecs)
  install(TARGETS graspability_imgcodecs graspability_pcl_io LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
endif()
if(GRASPABILITY_BUILD_APPS)
  install(TARGETS graspability_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
install(DIRECTORY hands/ DESTINATION ${CMAKE_INSTALL_DATADIR}/graspability/hands)
install(EXPORT graspabilityTargets NAMESPACE graspability::
  FILE graspability-targets.cmake DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/graspability)
install(EXPORT graspabilityIoTargets NAMESPACE graspability::
  FILE graspability-io-targets.cmake DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/graspability)
set(GRASPABILITY_HANDS_INSTALL_DIR ${CMAKE_INSTALL_DATADIR}/graspability/hands)
set(GRASPABILITY_CLI_INSTALL_DIR ${CMAKE_INSTALL_BINDIR})
configure_package_config_file(cmake/graspability-config.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/graspability-config.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/graspability
  PATH_VARS GRASPABILITY_HANDS_INSTALL_DIR GRASPABILITY_CLI_INSTALL_DIR)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/graspability-config-version.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/graspability-config.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/graspability-config-version.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/graspability)
