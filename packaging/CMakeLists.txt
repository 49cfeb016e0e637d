# Desktop integration and the Debian package (cpack -G DEB). One reverse-DNS id everywhere.
set(MONOSCOPE_APP_ID "io.github.monoscope.Monoscope")
if(MONOSCOPE_BUILD_GUI)
  install(FILES ${MONOSCOPE_APP_ID}.desktop DESTINATION ${CMAKE_INSTALL_DATADIR}/applications)
  install(FILES ${PROJECT_SOURCE_DIR}/resources/${MONOSCOPE_APP_ID}.svg
          DESTINATION ${CMAKE_INSTALL_DATADIR}/icons/hicolor/scalable/apps)
  install(FILES ${MONOSCOPE_APP_ID}.metainfo.xml DESTINATION ${CMAKE_INSTALL_DATADIR}/metainfo)
endif()
install(FILES ${PROJECT_SOURCE_DIR}/README.md ${PROJECT_SOURCE_DIR}/docs/parameters.md
        DESTINATION ${CMAKE_INSTALL_DOCDIR})

# Debian policy: the licence as doc/monoscope/copyright, the changelog as changelog.gz (a
# native package: the version has no Debian revision; gzip -9n: no name, no time stamp, so the
# package is reproducible), a man page per program.
install(FILES copyright DESTINATION ${CMAKE_INSTALL_DOCDIR})
set(MONOSCOPE_CHANGELOG_GZ ${CMAKE_CURRENT_BINARY_DIR}/changelog.gz)
add_custom_command(OUTPUT ${MONOSCOPE_CHANGELOG_GZ}
  COMMAND gzip -9n -c ${CMAKE_CURRENT_SOURCE_DIR}/changelog.Debian > ${MONOSCOPE_CHANGELOG_GZ}
  DEPENDS changelog.Debian VERBATIM)
set(package_files ${MONOSCOPE_CHANGELOG_GZ})
install(FILES ${MONOSCOPE_CHANGELOG_GZ} DESTINATION ${CMAKE_INSTALL_DOCDIR})

# Man pages generated from the programs' own --help (help2man), so they never disagree.
find_program(HELP2MAN help2man)
if(HELP2MAN)
  set(man_cli ${CMAKE_CURRENT_BINARY_DIR}/monoscope-cli.1.gz)
  add_custom_command(OUTPUT ${man_cli}
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/make_man.sh $<TARGET_FILE:monoscope-cli> ${PROJECT_VERSION}
            "batch front end to the Monoscope localization and SLAM core" ${man_cli} --commands
    DEPENDS monoscope-cli make_man.sh VERBATIM)
  list(APPEND package_files ${man_cli})
  install(FILES ${man_cli} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
  if(MONOSCOPE_BUILD_GUI)
    set(man_gui ${CMAKE_CURRENT_BINARY_DIR}/monoscope.1.gz)
    add_custom_command(OUTPUT ${man_gui}
      COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/make_man.sh $<TARGET_FILE:monoscope> ${PROJECT_VERSION}
              "localization and SLAM analysis with a single perspective camera" ${man_gui}
      DEPENDS monoscope make_man.sh VERBATIM)
    list(APPEND package_files ${man_gui})
    install(FILES ${man_gui} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
  endif()
else()
  message(WARNING "help2man not found (scripts/setup.sh installs it): no man pages")
endif()
add_custom_target(monoscope_package_files ALL DEPENDS ${package_files})

set(CPACK_GENERATOR "DEB")
set(CPACK_PACKAGE_NAME "monoscope")
set(CPACK_PACKAGE_VENDOR "Monoscope developers")
set(CPACK_PACKAGE_CONTACT "Monoscope developers <monoscope@users.noreply.github.com>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_PACKAGE_VERSION "${PROJECT_VERSION}")
set(CPACK_PACKAGING_INSTALL_PREFIX "/usr")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION "science")
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)   # dependencies from dpkg-shlibdeps
set(CPACK_DEBIAN_PACKAGE_GENERATE_SHLIBS ON)
set(CPACK_STRIP_FILES ON)
# The extended description only: CPack puts CPACK_PACKAGE_DESCRIPTION_SUMMARY before it as the
# synopsis (repeating it here is lintian's description-synopsis-is-duplicated).
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION
"Monoscope replays a wheeled robot's odometry and camera logs frame by frame,
estimates its pose and map with particle filters, and shows every decision
of the estimator. Includes the monoscope GUI and the monoscope-cli batch tool.")
include(CPack)
