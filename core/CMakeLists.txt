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
# ROS 1 bags (core/src/dataset/rosbag.cpp): Debian's librosbag-storage-dev and the message
# headers (libsensor-msgs-dev, libnav-msgs-dev, libtf2-msgs-dev; scripts/setup.sh installs
# them). Found by hand: their catkin CMake configs pull in catkin itself. No Qt among them.
find_path(MONOSCOPE_ROSBAG_INCLUDE rosbag/bag.h)
find_path(MONOSCOPE_ROS_MSGS_INCLUDE sensor_msgs/Image.h)
find_path(MONOSCOPE_NAV_MSGS_INCLUDE nav_msgs/Odometry.h)
find_path(MONOSCOPE_TF2_MSGS_INCLUDE tf2_msgs/TFMessage.h)
set(monoscope_rosbag_libs "")
foreach(lib rosbag_storage roscpp_serialization rostime cpp_common console_bridge roslz4
            class_loader boost_filesystem bz2)
  find_library(MONOSCOPE_LIB_${lib} ${lib})
  if(NOT MONOSCOPE_LIB_${lib})
    message(FATAL_ERROR "lib${lib} not found: the ROS 1 bag reader needs librosbag-storage-dev "
                        "(run scripts/setup.sh)")
  endif()
  list(APPEND monoscope_rosbag_libs ${MONOSCOPE_LIB_${lib}})
endforeach()
if(NOT MONOSCOPE_ROSBAG_INCLUDE OR NOT MONOSCOPE_ROS_MSGS_INCLUDE OR NOT MONOSCOPE_NAV_MSGS_INCLUDE
   OR NOT MONOSCOPE_TF2_MSGS_INCLUDE)
  message(FATAL_ERROR "ROS 1 headers not found: the bag reader needs librosbag-storage-dev, "
                      "libsensor-msgs-dev, libnav-msgs-dev and libtf2-msgs-dev (run scripts/setup.sh)")
endif()
# The rosbag headers include pluginlib's and what it includes, each one folder down in
# Debian's layout (/usr/include/pluginlib/pluginlib/...).
add_library(monoscope_rosbag INTERFACE)
foreach(h pluginlib/class_loader.hpp class_loader/class_loader.hpp rcutils/types.h
          rcpputils/filesystem_helper.hpp ament_index_cpp/get_package_prefix.hpp)
  string(REGEX REPLACE "/.*" "" d ${h})
  find_path(MONOSCOPE_INC_${d} ${h} PATH_SUFFIXES ${d})
  if(NOT MONOSCOPE_INC_${d})
    message(FATAL_ERROR "${h} not found: the bag reader needs librosbag-storage-dev (run "
                        "scripts/setup.sh)")
  endif()
  target_include_directories(monoscope_rosbag SYSTEM INTERFACE ${MONOSCOPE_INC_${d}})
endforeach()
target_link_libraries(monoscope_rosbag INTERFACE ${monoscope_rosbag_libs})

target_link_libraries(monoscope_core
  PUBLIC Eigen3::Eigen ${OpenCV_LIBS} Threads::Threads
  PRIVATE nlohmann_json::nlohmann_json monoscope_rosbag)
target_include_directories(monoscope_core SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
set_target_properties(monoscope_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_definitions(monoscope_core PUBLIC EIGEN_MPL2_ONLY)
monoscope_warnings(monoscope_core)
monoscope_assert_no_qt(monoscope_core)
