# GUI tests: need an X server (run under xvfb-run; scripts/test.sh does). Label gui.
set(CMAKE_AUTOMOC ON)
add_library(monoscope_gui_test_support STATIC gui_test_main.cpp image_compare.cpp image_compare.h
            gui_test_helpers.cpp gui_test_helpers.h)
target_include_directories(monoscope_gui_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(monoscope_gui_test_support PUBLIC monoscope_gui_app monoscope_test_support
                      Qt5::Test GTest::gtest)
target_compile_definitions(monoscope_gui_test_support PUBLIC
  MONOSCOPE_BASELINE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/baselines"
  MONOSCOPE_GUI_PATH="$<TARGET_FILE:monoscope>")
monoscope_warnings(monoscope_gui_test_support)

# The demo log (test_gui_demo) is generated once per build folder into its own cache, not the
# user's: CI stays self-contained. The fixture generates it before any GUI test runs.
set(MONOSCOPE_TEST_CACHE "${CMAKE_BINARY_DIR}/test-cache")
# It also writes a short camera log (images, no bearings, a SURF landmark map) for
# test_gui_camera: MCL's camera mode with SURF matching and the Hungarian assignment.
add_test(NAME gui_demo_log COMMAND sh -c "\"$1\" simulate --demo && \"$1\" simulate --out \"$2\" --set sim_frames=30 --set sim_surf_map=true --set sim_bearings=false"
         sh $<TARGET_FILE:monoscope-cli> ${MONOSCOPE_TEST_CACHE}/camera-log)
set_tests_properties(gui_demo_log PROPERTIES LABELS gui TIMEOUT 600 FIXTURES_SETUP monoscope_demo_log
                     ENVIRONMENT "XDG_CACHE_HOME=${MONOSCOPE_TEST_CACHE}")

file(GLOB gui_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src IN LISTS gui_tests)
  get_filename_component(n ${src} NAME_WE)
  monoscope_add_gtest(${n} SOURCES ${src} LIBS monoscope_gui_test_support LABEL gui TIMEOUT 300
                      ENVIRONMENT "XDG_CACHE_HOME=${MONOSCOPE_TEST_CACHE}"
                      FIXTURES_REQUIRED monoscope_demo_log)
  add_dependencies(${n} monoscope)
  vtk_module_autoinit(TARGETS ${n} MODULES ${VTK_LIBRARIES})
endforeach()
