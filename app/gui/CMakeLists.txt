# monoscope: the GUI. The main window only wires views (widgets/) to core; everything but
# main.cpp is a library so the GUI tests drive the same window.
set(CMAKE_AUTOMOC ON)
add_library(monoscope_gui_app STATIC main_window.cpp main_window.h main_window_views.cpp
            main_window_menus.cpp main_window_files.cpp app_setup.cpp app_setup.h
            session_controller.cpp session_controller.h result_adapters.cpp result_adapters.h
            stop_signals.cpp stop_signals.h)
target_include_directories(monoscope_gui_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(monoscope_gui_app PUBLIC monoscope::widgets)
vtk_module_autoinit(TARGETS monoscope_gui_app MODULES ${VTK_LIBRARIES})
monoscope_warnings(monoscope_gui_app)

add_executable(monoscope main.cpp)
target_link_libraries(monoscope PRIVATE monoscope_gui_app)
target_compile_definitions(monoscope PRIVATE MONOSCOPE_VERSION="${PROJECT_VERSION}")
vtk_module_autoinit(TARGETS monoscope MODULES ${VTK_LIBRARIES})
monoscope_warnings(monoscope)
install(TARGETS monoscope RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
