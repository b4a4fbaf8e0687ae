# A project outside the graspability tree that uses only the *installed* core
# (no io component) from a C++-only project: no pcl_io, no VTK, no C language.
#   cmake -S tests/consumer/core -B /tmp/consumer-core -DCMAKE_PREFIX_PATH=<install prefix>
#   cmake --build /tmp/consumer-core && /tmp/consumer-core/graspability_consumer_core
# scripts/test.sh builds and runs it against a fresh `cmake --install`. It checks:
#   - an unknown component fails with a message that names it;
#   - the core package brings no graspability::io, no pcl_io and no private
#     compile definition of PCL (DISABLE_PCAP, DISABLE_PNG);
#   - GraspabilityEstimation<pcl::PointXYZI> (not precompiled) does not compile
#     without PCL_NO_PRECOMPILE, with a static_assert that names the fix
#     (try_compile, at configure time);
#   - with PCL_NO_PRECOMPILE it compiles header-only and finds grasps
#     (graspability_consumer_core, on the synthetic box scene).
cmake_minimum_required(VERSION 3.16)
project(graspability_consumer_core LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(graspability 0.1 QUIET COMPONENTS no_such_component)
if(graspability_FOUND OR NOT graspability_NOT_FOUND_MESSAGE MATCHES "unknown component 'no_such_component'")
  message(FATAL_ERROR "consumer: find_package(graspability COMPONENTS no_such_component) should "
                      "fail naming the component (found: ${graspability_FOUND}, message: "
                      "${graspability_NOT_FOUND_MESSAGE})")
endif()

find_package(graspability 0.1 REQUIRED)
foreach(_target graspability::io pcl_io)
  if(TARGET ${_target})
    message(FATAL_ERROR "consumer: find_package(graspability) without COMPONENTS io defined ${_target}")
  endif()
endforeach()
foreach(_target graspability::graspability graspability::synthetic)
  get_target_property(_defs ${_target} INTERFACE_COMPILE_DEFINITIONS)
  if(_defs MATCHES "DISABLE_")
    message(FATAL_ERROR "consumer: ${_target} exports PCL's private definitions: ${_defs}")
  endif()
endforeach()

# A point type the library is not precompiled for, without PCL_NO_PRECOMPILE:
# must stop at the static_assert, not at the linker.
try_compile(_not_precompiled_compiles ${CMAKE_CURRENT_BINARY_DIR}/not_precompiled
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/not_precompiled.cpp
  LINK_LIBRARIES graspability::graspability
  CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON
  OUTPUT_VARIABLE _not_precompiled_output)
if(_not_precompiled_compiles OR NOT _not_precompiled_output MATCHES "define PCL_NO_PRECOMPILE")
  message(FATAL_ERROR "consumer: GraspabilityEstimation<pcl::PointXYZI> without PCL_NO_PRECOMPILE "
                      "should fail to compile with graspability's static_assert; output:\n"
                      "${_not_precompiled_output}")
endif()
message(STATUS "consumer: GraspabilityEstimation<pcl::PointXYZI> without PCL_NO_PRECOMPILE is "
               "refused at compile time (as expected)")

add_executable(graspability_consumer_core xyzi.cpp)
target_link_libraries(graspability_consumer_core PRIVATE graspability::graspability
  graspability::synthetic)
target_compile_definitions(graspability_consumer_core PRIVATE PCL_NO_PRECOMPILE
  GRASPABILITY_CONSUMER_HANDS_DIR="${graspability_HANDS_DIR}"
  GRASPABILITY_CONSUMER_PACKAGE_VERSION="${graspability_VERSION}")
