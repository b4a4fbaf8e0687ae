# The `graspability` Python module (pybind11, NumPy arrays in and out). Built
# into <build>/python/; installed into GRASPABILITY_PYTHON_INSTALL_DIR.

# Default: Debian's layout, on the sys.path of /usr/bin/python3 for the prefix
# /usr; for other prefixes set PYTHONPATH=<prefix>/lib/python3/dist-packages.
set(GRASPABILITY_PYTHON_INSTALL_DIR "lib/python3/dist-packages" CACHE STRING
    "Folder of the installed Python module, relative to the install prefix")

# NO_EXTRAS: no LTO (the libraries are shared anyway) and a faster build.
pybind11_add_module(graspability_python MODULE NO_EXTRAS graspability_module.cpp conversions.cpp
                    graspnet.cpp options.cpp results.cpp)
target_compile_options(graspability_python PRIVATE ${GRASPABILITY_WARNINGS})
target_include_directories(graspability_python PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(graspability_python PRIVATE graspability_io graspability_detect_settings)
# The installed module finds the installed libraries of ${CMAKE_INSTALL_LIBDIR}.
file(RELATIVE_PATH _graspability_python_to_lib "/${GRASPABILITY_PYTHON_INSTALL_DIR}"
     "/${CMAKE_INSTALL_LIBDIR}")
set_target_properties(graspability_python PROPERTIES
  OUTPUT_NAME graspability
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python
  INSTALL_RPATH "$ORIGIN/${_graspability_python_to_lib}")
install(TARGETS graspability_python LIBRARY DESTINATION ${GRASPABILITY_PYTHON_INSTALL_DIR})

if(GRASPABILITY_BUILD_TESTS)
  # tests/python/*.py with pytest, on the module of this build. The tests find
  # the data (../shared/data) and the CLI (GRASPABILITY_CLI) themselves.
  set(_graspability_python_env
    "PYTHONPATH=$<TARGET_FILE_DIR:graspability_python>"
    "PYTHONDONTWRITEBYTECODE=1"
    "GRASPABILITY_CACHE_DIR=${CMAKE_BINARY_DIR}/test-bank-cache")
  if(TARGET graspability_cli)
    list(APPEND _graspability_python_env "GRASPABILITY_CLI=$<TARGET_FILE:graspability_cli>")
  endif()
  add_test(NAME python_bindings
    COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
            ${PROJECT_SOURCE_DIR}/tests/python
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(python_bindings PROPERTIES ENVIRONMENT "${_graspability_python_env}")
endif()
