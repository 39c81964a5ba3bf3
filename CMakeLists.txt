cmake_minimum_required(VERSION 3.25)
project(vorex VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(VOREX_WERROR "Treat warnings as errors" OFF)
option(VOREX_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(VOREX_BUILD_BENCH "Build the Google Benchmark targets in bench/" ON)
# The libFuzzer build (fuzz/, the `fuzz` preset, Clang only): every source is instrumented for
# coverage and built with ASan + UBSan, and only core/, proto/ and fuzz/ are configured, so the
# fuzz build never compiles torch, the server or the tests.
option(VOREX_FUZZ "Build only the libFuzzer targets in fuzz/ (Clang)" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

add_compile_options(-Wall -Wextra -Wpedantic)
# GCC 12's -Wrestrict misfires inside libstdc++'s std::string::replace at -O2/-O3 (GCC bug
# 105329, fixed in 13); it would fail -Werror builds on code that does nothing wrong.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  add_compile_options(-Wno-restrict)
endif()
if(VOREX_WERROR)
  add_compile_options(-Werror)
endif()
if(VOREX_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()
if(VOREX_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "VOREX_FUZZ needs Clang (libFuzzer); use the `fuzz` preset")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(GTest REQUIRED)

# Debian splits OpenCV into per-module -dev packages that ship no CMake config; we only need
# three modules, so we locate them directly.
find_path(OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
foreach(mod core imgproc imgcodecs)
  find_library(OPENCV_${mod}_LIB opencv_${mod} REQUIRED)
  add_library(opencv::${mod} UNKNOWN IMPORTED)
  set_target_properties(opencv::${mod} PROPERTIES
    IMPORTED_LOCATION ${OPENCV_${mod}_LIB}
    INTERFACE_INCLUDE_DIRECTORIES ${OPENCV_INCLUDE_DIR})
endforeach()

enable_testing()
include(GoogleTest)

# Every unit test executable is also a dependency of `unit_tests`, which the sanitizer build
# builds alone.
add_custom_target(unit_tests)

# vorex_add_test(NAME SOURCE LIBS...): a unit test beside the code, labelled "unit".
function(vorex_add_test name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest_main GTest::gmock)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS unit ENVIRONMENT "VOREX_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  add_dependencies(unit_tests ${name})
endfunction()

# vorex_add_integration_test(NAME SOURCE LIBS...): a test in tests/, labelled "integration".
function(vorex_add_integration_test name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest_main GTest::gmock)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS integration ENVIRONMENT "VOREX_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endfunction()

# Layers, each a library; a layer links only the layers above it (see ../shared/DESIGN.md).
add_subdirectory(core)
add_subdirectory(proto)
if(VOREX_FUZZ)
  add_subdirectory(fuzz)
  return()  # the fuzz targets link core/ and proto/ only
endif()
add_subdirectory(policy)
add_subdirectory(client)
add_subdirectory(sim)
add_subdirectory(storage)
add_subdirectory(server)
add_subdirectory(web_export)
add_subdirectory(cli)
add_subdirectory(tests)
if(VOREX_BUILD_BENCH AND NOT VOREX_SANITIZE)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
