# A project outside the graspability tree that uses the *installed* package with
# its io component, in a PCL pipeline:
#   cmake -S tests/consumer/io -B /tmp/consumer-io -DCMAKE_PREFIX_PATH=<install prefix>
#   cmake --build /tmp/consumer-io && /tmp/consumer-io/graspability_consumer [cloud.pcd]
# scripts/test.sh builds and runs it against a fresh `cmake --install` (on
# clouds/box.pcd). The core alone, from a C++-only project: ../core.
cmake_minimum_required(VERSION 3.16)
# C: PCL's io component pulls in VTK, whose MPI target needs the C language.
project(graspability_consumer LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(graspability 0.1 REQUIRED COMPONENTS io)
if(NOT graspability_io_FOUND OR NOT TARGET graspability::io)
  message(FATAL_ERROR "consumer: find_package(graspability COMPONENTS io) gave no graspability::io")
endif()
foreach(_target graspability::graspability graspability::io)
  get_target_property(_defs ${_target} INTERFACE_COMPILE_DEFINITIONS)
  if(_defs MATCHES "DISABLE_")
    message(FATAL_ERROR "consumer: ${_target} exports PCL's private definitions: ${_defs}")
  endif()
endforeach()
# The pipeline's own PCL module (pcl::PassThrough).
find_package(PCL 1.12 REQUIRED COMPONENTS filters)

add_executable(graspability_consumer main.cpp)
target_link_libraries(graspability_consumer PRIVATE graspability::graspability graspability::io
  graspability::synthetic pcl_filters)
target_compile_definitions(graspability_consumer PRIVATE
  GRASPABILITY_CONSUMER_HANDS_DIR="${graspability_HANDS_DIR}")
