# monoscope-cli: the Qt-free batch tool. Links core only.
# One file per subcommand (cmd_*.cpp); each registers itself, so a new command adds a file.
file(GLOB MONOSCOPE_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(monoscope-cli ${MONOSCOPE_CLI_SOURCES})
target_link_libraries(monoscope-cli PRIVATE monoscope::core)
target_compile_definitions(monoscope-cli PRIVATE MONOSCOPE_VERSION="${PROJECT_VERSION}")
monoscope_warnings(monoscope-cli)
monoscope_assert_no_qt(monoscope-cli)
install(TARGETS monoscope-cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# The version a sweep run records in its result.json (cmd_sweep.cpp).
target_compile_definitions(monoscope-cli PRIVATE MONOSCOPE_VERSION="${PROJECT_VERSION}")
