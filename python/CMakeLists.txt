# The `penumbra` Python module (pybind11): build/<preset>/python/penumbra*.so.
pybind11_add_module(penumbra_python penumbra_module.cpp)
set_target_properties(penumbra_python PROPERTIES
  OUTPUT_NAME penumbra
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_link_libraries(penumbra_python PRIVATE penumbra_output TBB::tbb penumbra_warnings)

if(PENUMBRA_BUILD_TESTS)
  # The pytest suite, run by the interpreter the module was built for, with
  # the module's folder on its path and the command line beside it for the
  # tests that compare the two. No cache folder or bytecode in the source
  # tree.
  add_test(NAME python.pytest
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python.pytest PROPERTIES
    TIMEOUT 600
    ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1;PYTHONPATH=$<TARGET_FILE_DIR:penumbra_python>;PENUMBRA_BINARY=$<TARGET_FILE:penumbra>;PENUMBRA_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endif()
