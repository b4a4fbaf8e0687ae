find_package(GTest REQUIRED)
include(GoogleTest)
# valijson (header-only): test_cli validates the JSON against docs/grasps.schema.json.
find_path(GRASPABILITY_VALIJSON_INCLUDE_DIR valijson/validator.hpp)
if(NOT GRASPABILITY_VALIJSON_INCLUDE_DIR)
  message(FATAL_ERROR "graspability tests: valijson not found (Debian: apt-get install "
                      "libvalijson-dev, or run scripts/install-deps.sh)")
endif()

# The real captures of the tests that use them (they skip when it is absent).
set(GRASPABILITY_TEST_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Folder of the real sensor captures (shared/data) the tests read")

# Every tests/test_<name>.cpp is one gtest executable. tests/support/*.cpp is
# shared helper code (scene checks; the files, scenes and messages that several
# test_io_*, test_hostile_* or test_height_map_* executables use) linked into
# each of them.
file(GLOB GRASPABILITY_TEST_SUPPORT CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
add_library(graspability_test_support STATIC ${GRASPABILITY_TEST_SUPPORT})
# opencv_imgcodecs and pcl_io: tests write and read their own images and PCD
# files (the library opens both lazily, through its plugins).
target_link_libraries(graspability_test_support PUBLIC graspability_io graspability_synthetic GTest::gtest
  opencv_imgcodecs pcl_io)
target_include_directories(graspability_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(graspability_test_support PUBLIC
  GRASPABILITY_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  GRASPABILITY_DATA_DIR="${GRASPABILITY_TEST_DATA_DIR}")

set(GRASPABILITY_TEST_BANK_CACHE ${CMAKE_BINARY_DIR}/test-bank-cache)
file(GLOB GRASPABILITY_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(test_source ${GRASPABILITY_TESTS})
  get_filename_component(test_name ${test_source} NAME_WE)
  add_executable(${test_name} ${test_source})
  target_compile_options(${test_name} PRIVATE ${GRASPABILITY_WARNINGS})
  target_include_directories(${test_name} PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_include_directories(${test_name} SYSTEM PRIVATE ${GRASPABILITY_VALIJSON_INCLUDE_DIR})
  target_link_libraries(${test_name} PRIVATE graspability_test_support graspability_io
    graspability_bench graspability_synthetic nlohmann_json::nlohmann_json GTest::gtest_main
    # Tests may include the library's internal headers (src/**/*.h), whose inline
    # code calls FFTW; a shared libgraspability does not pass its private
    # dependencies on.
    PkgConfig::FFTW3F)
  if(test_name STREQUAL "test_eval")
    target_link_libraries(${test_name} PRIVATE graspability_eval)
  endif()
  if(test_name STREQUAL "test_detect_options")
    target_link_libraries(${test_name} PRIVATE graspability_detect_settings)
  endif()
  graspability_add_sanitizer_defaults(${test_name})
  # Each build's tests keep their own bank cache (a Release build's banks are
  # not a sanitizer build's), not the user's ~/.cache.
  # Two properties of one value each: a list of two in ENVIRONMENT loses its
  # second entry on the way through gtest_discover_tests() (the tests needing
  # GRASPABILITY_CLI then skipped, silently, from 6ae5cba until this fix).
  # ENVIRONMENT_MODIFICATION needs CTest >= 3.22 (Debian 12: 3.25); an older
  # CTest ignores it and the tests share the user's bank cache.
  set(_test_properties ENVIRONMENT_MODIFICATION
      "GRASPABILITY_CACHE_DIR=set:${GRASPABILITY_TEST_BANK_CACHE}")
  if(TARGET graspability_cli)
    list(APPEND _test_properties ENVIRONMENT "GRASPABILITY_CLI=$<TARGET_FILE:graspability_cli>")
  endif()
  gtest_discover_tests(${test_name} DISCOVERY_TIMEOUT 60 PROPERTIES ${_test_properties})
endforeach()
