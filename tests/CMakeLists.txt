# tests/<module>/ mirrors src/<module>/. Each module's tests form one GoogleTest
# binary linked against that module only, so a module can be built and tested
# on its own; CTest runs them all.
include(GoogleTest)
file(GLOB test_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${test_dirs})
  if(NOT IS_DIRECTORY ${dir})
    continue()
  endif()
  get_filename_component(module ${dir} NAME)
  file(GLOB sources CONFIGURE_DEPENDS ${dir}/*_test.cpp)
  if(NOT sources)
    continue()
  endif()
  set(lib penumbra_${module})
  if(module STREQUAL "app")
    set(lib penumbra_output)
  endif()
  add_executable(test_${module} ${sources})
  target_link_libraries(test_${module} PRIVATE ${lib} GTest::gtest_main TBB::tbb
                        nlohmann_json::nlohmann_json penumbra_warnings)
  target_include_directories(test_${module} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(test_${module} PRIVATE
    PENUMBRA_BINARY="$<TARGET_FILE:penumbra>"
    PENUMBRA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(module STREQUAL "app" OR module STREQUAL "output")
    add_dependencies(test_${module} penumbra)
  endif()
  gtest_discover_tests(test_${module} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
endforeach()
# Tests that write or read glTF and OpenEXR files themselves (the oracles
# read the files with the libraries, not with the code under test; the
# scene tests write their glTF inputs with tinygltf).
target_link_libraries(test_scene PRIVATE TinyGLTF::TinyGLTF)
target_link_libraries(test_output PRIVATE TinyGLTF::TinyGLTF OpenEXR::OpenEXR)
# The viewer's test loads the page in headless Chromium (Debian's chromium,
# installed by scripts/setup.sh); without it that test fails and says so.
find_program(PENUMBRA_CHROMIUM NAMES chromium chromium-browser)
target_compile_definitions(test_app PRIVATE PENUMBRA_CHROMIUM="${PENUMBRA_CHROMIUM}")
# The command line's spelling of options, tested on its own as well as
# through the binary (app/option_flags_cli_test.cpp).
target_sources(test_app PRIVATE ${PROJECT_SOURCE_DIR}/src/app/option_flags.cpp)
# The parsers' entry points (no GoogleTest): their seed inputs replayed.
add_subdirectory(parsers)
