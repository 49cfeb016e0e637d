# core: the Qt-free estimator library. Every module's sources are picked up from src/
# (one folder or file per module), so a new module adds files, not CMake edits.
file(GLOB_RECURSE MONOSCOPE_CORE_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
file(GLOB_RECURSE MONOSCOPE_CORE_HEADERS CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/include/monoscope/*.h)
add_library(monoscope_core STATIC ${MONOSCOPE_CORE_SOURCES} ${MONOSCOPE_CORE_HEADERS})
add_library(monoscope::core ALIAS monoscope_core)
target_include_directories(monoscope_core
  PUBLIC  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(monoscope_core
  PUBLIC Eigen3::Eigen ${OpenCV_LIBS} Threads::Threads
  PRIVATE nlohmann_json::nlohmann_json)
target_include_directories(monoscope_core SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
set_target_properties(monoscope_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_definitions(monoscope_core PUBLIC EIGEN_MPL2_ONLY)
monoscope_warnings(monoscope_core)
monoscope_assert_no_qt(monoscope_core)
