# A project outside the graspability tree that uses the *installed* package:
#   cmake -S tests/consumer -B /tmp/consumer -DCMAKE_PREFIX_PATH=<install prefix>
#   cmake --build /tmp/consumer && /tmp/consumer/graspability_consumer [cloud.pcd]
# scripts/test.sh builds and runs it against a fresh `cmake --install`.
cmake_minimum_required(VERSION 3.16)
# C: PCL's io component pulls in VTK, whose MPI target needs the C language.
project(graspability_consumer LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(graspability 0.1 REQUIRED)

add_executable(graspability_consumer main.cpp)
target_link_libraries(graspability_consumer PRIVATE graspability::graspability graspability::io
  graspability::synthetic)
target_compile_definitions(graspability_consumer PRIVATE
  GRASPABILITY_CONSUMER_HANDS_DIR="${graspability_HANDS_DIR}")
