# libFuzzer targets (GRASPABILITY_BUILD_FUZZERS=ON, clang; see cmake/Sanitizers.cmake).
# Each fuzz_<name> reads the seeds in corpus/<name>/; scripts/fuzz.sh runs them.
# ctest replays every seed and every saved reproducer in regressions/<name>/
# once (fuzz_replay_<name>), so a fixed crash stays fixed.
set(GRASPABILITY_FUZZERS fuzz_hand_yaml fuzz_bank_load fuzz_pcd fuzz_depth_npy fuzz_depth_png)

# Reproducers of findings not fixed yet (regressions/KNOWN_OPEN) are not replayed.
set(known_open_files "")
set(known_open_list ${CMAKE_CURRENT_SOURCE_DIR}/regressions/KNOWN_OPEN)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${known_open_list})
if(EXISTS ${known_open_list})
  file(STRINGS ${known_open_list} known_open_lines REGEX "^[a-z_]+ [^ ]+")
  foreach(line ${known_open_lines})
    string(REGEX MATCH "^([a-z_]+) ([^ ]+)" _ "${line}")
    list(APPEND known_open_files ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${CMAKE_MATCH_1}/${CMAKE_MATCH_2})
  endforeach()
endif()

foreach(fuzzer ${GRASPABILITY_FUZZERS})
  add_executable(${fuzzer} ${fuzzer}.cpp)
  target_compile_options(${fuzzer} PRIVATE ${GRASPABILITY_WARNINGS})
  target_link_libraries(${fuzzer} PRIVATE graspability_io)
  target_link_options(${fuzzer} PRIVATE -fsanitize=fuzzer)
  graspability_add_sanitizer_defaults(${fuzzer})
  if(GRASPABILITY_BUILD_TESTS)
    file(GLOB replay_inputs CONFIGURE_DEPENDS
      ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${fuzzer}/*
      ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${fuzzer}/*)
    foreach(open_file ${known_open_files})
      list(REMOVE_ITEM replay_inputs ${open_file})
    endforeach()
    if(replay_inputs)
      add_test(NAME fuzz_replay_${fuzzer} COMMAND ${fuzzer} ${replay_inputs})
    endif()
  endif()
endforeach()

add_executable(fuzz_make_corpus make_corpus.cpp)
target_link_libraries(fuzz_make_corpus PRIVATE graspability_io graspability_synthetic opencv_imgcodecs pcl_io)
graspability_add_sanitizer_defaults(fuzz_make_corpus)
