cmake_minimum_required(VERSION 3.25)
project(penumbra VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CGAL_DO_NOT_WARN_ABOUT_CMAKE_BUILD_TYPE TRUE)

option(PENUMBRA_WERROR "Treat warnings as errors" OFF)
option(PENUMBRA_BUILD_TESTS "Build the test suite" ON)
option(PENUMBRA_BUILD_BENCH "Build the benchmarks" ON)
option(PENUMBRA_BUILD_PYTHON "Build the Python module (pybind11)" ON)
# libFuzzer builds of the parsers' entry points (tests/parsers/): clang only,
# every library instrumented for coverage and built with ASan and UBSan.
option(PENUMBRA_PARSER_TARGETS "Build the coverage-guided parser targets (clang)" OFF)

if(PENUMBRA_PARSER_TARGETS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "PENUMBRA_PARSER_TARGETS needs clang (libFuzzer): "
                        "use the preset `parsers` (cmake --preset parsers)")
  endif()
  # Any sanitizer report ends the run as a crash, as libFuzzer expects.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer
                      -fsanitize-ignorelist=${PROJECT_SOURCE_DIR}/tests/parsers/ignorelist.txt)
  add_link_options(-fsanitize=address,undefined)
endif()

# The Python module is a shared library that links the static libraries of
# src/, so they are compiled position independent.
if(PENUMBRA_BUILD_PYTHON)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

find_package(CGAL REQUIRED)
find_package(embree 3.13 REQUIRED)
find_package(TBB REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json REQUIRED)
find_package(tinyobjloader REQUIRED)
find_package(CLI11 REQUIRED)
find_package(TinyGLTF CONFIG REQUIRED)
find_package(OpenEXR 3 CONFIG REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)

# Warnings for the project's own code (not for dependencies).
add_library(penumbra_warnings INTERFACE)
target_compile_options(penumbra_warnings INTERFACE -Wall -Wextra -Wno-unused-parameter
                       $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
if(PENUMBRA_WERROR)
  target_compile_options(penumbra_warnings INTERFACE -Werror)
endif()

add_subdirectory(viewer)
add_subdirectory(src)

if(PENUMBRA_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
elseif(PENUMBRA_PARSER_TARGETS)
  add_subdirectory(tests/parsers)
endif()

if(PENUMBRA_BUILD_PYTHON)
  # The presets name the interpreter (Python3_EXECUTABLE): Debian's, whose
  # numpy, pytest and matplotlib the tests and examples use.
  find_package(Python3 3.9 REQUIRED COMPONENTS Interpreter Development.Module NumPy)
  find_package(pybind11 2.10 CONFIG REQUIRED)
  add_subdirectory(python)
endif()

if(PENUMBRA_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
