# widgets: Qt 5 + VTK 9.1 views. Each view renders core's result structs and knows nothing of
# the main window. Sources are globbed.
set(CMAKE_AUTOMOC ON)
file(GLOB MONOSCOPE_WIDGETS_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/include/monoscope_widgets/*.h)
add_library(monoscope_widgets STATIC ${MONOSCOPE_WIDGETS_SOURCES})
add_library(monoscope::widgets ALIAS monoscope_widgets)
target_include_directories(monoscope_widgets PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(monoscope_widgets PUBLIC monoscope::core Qt5::Widgets Qt5::OpenGL ${VTK_LIBRARIES})
vtk_module_autoinit(TARGETS monoscope_widgets MODULES ${VTK_LIBRARIES})
monoscope_warnings(monoscope_widgets)
