cmake_minimum_required(VERSION 3.25)
# VTK's CMake config looks for MPI's C interface, so C must be enabled too.
project(monoscope VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Localization and SLAM analysis with a single perspective camera")

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(MONOSCOPE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MONOSCOPE_BUILD_GUI "Build the Qt/VTK GUI (widgets, monoscope)" ON)
option(MONOSCOPE_BUILD_TESTS "Build the tests" ON)
option(MONOSCOPE_BUILD_BENCH "Build the benchmarks" ON)
option(MONOSCOPE_FUZZ "Build the libFuzzer targets tests/fuzz/fuzz_* (needs clang: \
-DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14)" OFF)
set(MONOSCOPE_SHARED_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH
    "Read-only test data (Oxford, MRCLAM). Tests that need it skip when it is absent.")

include(cmake/MonoscopeWarnings.cmake)
if(MONOSCOPE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(MONOSCOPE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "MONOSCOPE_FUZZ needs clang (Debian: clang-14 libclang-rt-14-dev): "
                        "-DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14")
  endif()
  # Everything instrumented for coverage and checked by ASan and UBSan; the fuzz targets add
  # libFuzzer's main (tests/fuzz/CMakeLists.txt).
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

include(GNUInstallDirs)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs features2d calib3d)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Threads REQUIRED)

add_subdirectory(core)
add_subdirectory(app/cli)
if(MONOSCOPE_BUILD_GUI)
  find_package(Qt5 5.15 REQUIRED COMPONENTS Core Gui Widgets OpenGL Test)
  find_package(VTK 9.1 REQUIRED COMPONENTS
    GUISupportQt RenderingOpenGL2 RenderingContextOpenGL2 ChartsCore ViewsContext2D
    RenderingFreeType RenderingAnnotation InteractionStyle FiltersSources FiltersCore CommonCore)
  add_subdirectory(widgets)
  add_subdirectory(app/gui)
endif()

if(MONOSCOPE_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(MONOSCOPE_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
if(MONOSCOPE_FUZZ)
  enable_testing()
  add_subdirectory(tests/fuzz)
endif()

add_subdirectory(packaging)
