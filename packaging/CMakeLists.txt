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
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION
"Localization and SLAM analysis with a single perspective camera
 Monoscope replays a wheeled robot's odometry and camera logs frame by frame,
 estimates its pose and map with particle filters, and shows every decision
 of the estimator. Includes the monoscope GUI and the monoscope-cli batch tool.")
include(CPack)
