# Tests. Labels: core (no display needed), gui (needs an X server: run under xvfb-run),
# packaging. Every tests/core/test_*.cpp and tests/gui/test_*.cpp becomes its own binary;
# a folder with its own CMakeLists.txt below tests/core or tests/gui is added as well.

add_library(monoscope_test_support STATIC support/test_support.cpp)
target_include_directories(monoscope_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(monoscope_test_support PUBLIC GTest::gtest monoscope::core)
target_compile_definitions(monoscope_test_support PUBLIC
  MONOSCOPE_SHARED_DATA_DIR="${MONOSCOPE_SHARED_DATA_DIR}"
  MONOSCOPE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  MONOSCOPE_BINARY_DIR="${PROJECT_BINARY_DIR}"
  MONOSCOPE_CLI_PATH="$<TARGET_FILE:monoscope-cli>")
monoscope_warnings(monoscope_test_support)

# monoscope_add_gtest(NAME SOURCES ... [LIBS ...] [LABEL core|gui] [TIMEOUT s])
function(monoscope_add_gtest name)
  # ENVIRONMENT / FIXTURES_REQUIRED: optional ctest properties of every test in the binary.
  cmake_parse_arguments(T "" "LABEL;TIMEOUT;ENVIRONMENT;FIXTURES_REQUIRED" "SOURCES;LIBS" ${ARGN})
  if(NOT T_LABEL)
    set(T_LABEL core)
  endif()
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 600)
  endif()
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE monoscope_test_support ${T_LIBS})
  if(NOT T_LABEL STREQUAL "gui")
    target_link_libraries(${name} PRIVATE GTest::gtest_main)
  endif()
  add_dependencies(${name} monoscope-cli)
  monoscope_warnings(${name})
  # PRE_TEST: discovery runs when ctest runs, not at build time (GUI binaries need a display).
  set(props LABELS ${T_LABEL} TIMEOUT ${T_TIMEOUT})
  if(T_ENVIRONMENT)
    list(APPEND props ENVIRONMENT ${T_ENVIRONMENT})
  endif()
  if(T_FIXTURES_REQUIRED)
    list(APPEND props FIXTURES_REQUIRED ${T_FIXTURES_REQUIRED})
  endif()
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60 PROPERTIES ${props})
endfunction()

# The long data runs (MRCLAM dataset 6, camera SLAM, simulated camera logs, the Oxford
# evaluation): minutes each alone (the largest, SlamMrclam's five seeds: about 15 CPU minutes on
# two threads), up to 8 times that on a loaded 2-core machine (a load of 16). Their timeout
# leaves that room; a timeout is for a hang, never a speed check.
set(monoscope_long_tests test_slam_mrclam test_localization_mrclam test_dataset_mrclam
    test_slam_camera test_slam_refine test_localization_sim test_features_evaluation
    test_features_invariance test_simulator test_slam)
# MONOSCOPE_CORE_TESTS: build only these core test binaries (the sanitizer stage of
# scripts/test.sh builds a subset); empty builds every one.
set(MONOSCOPE_CORE_TESTS "" CACHE STRING "Core test binaries to build (e.g. test_params;test_slam); empty: all")
file(GLOB core_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/core/test_*.cpp)
foreach(src IN LISTS core_tests)
  get_filename_component(n ${src} NAME_WE)
  if(MONOSCOPE_CORE_TESTS AND NOT n IN_LIST MONOSCOPE_CORE_TESTS)
    continue()
  endif()
  if(n IN_LIST monoscope_long_tests)
    monoscope_add_gtest(${n} SOURCES ${src} LABEL core TIMEOUT 7200)
  else()
    monoscope_add_gtest(${n} SOURCES ${src} LABEL core)
  endif()
endforeach()
# test_rosbag writes its bags with the library the reader reads them with.
if(TARGET test_rosbag)
  target_link_libraries(test_rosbag PRIVATE monoscope_rosbag)
endif()
file(GLOB core_dirs CONFIGURE_DEPENDS LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/core/*)
foreach(d IN LISTS core_dirs)
  if(IS_DIRECTORY ${d} AND EXISTS ${d}/CMakeLists.txt)
    add_subdirectory(${d})
  endif()
endforeach()

if(MONOSCOPE_BUILD_GUI)
  add_subdirectory(gui)
endif()

add_test(NAME packaging.deb_installs
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/packaging/check_deb.sh ${PROJECT_BINARY_DIR})
set_tests_properties(packaging.deb_installs PROPERTIES LABELS packaging TIMEOUT 900)
