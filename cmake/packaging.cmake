# Installation and the Debian package (`cpack -G DEB` in a build folder gives
# actiond_<version>_<arch>.deb). The layout is Debian's: programs in /usr/bin, models in
# /usr/share/actiond/models (where the daemon looks, model_locator.cpp), the config as a conffile
# in /etc/actiond, the unit in /lib/systemd/system, the user from sysusers.d, the state directory
# from tmpfiles.d. docs/deploy.md lists the contents.

# A package installs into /usr; cmake --install --prefix elsewhere still works (relative paths).
if(CMAKE_INSTALL_PREFIX_INITIALIZED_TO_DEFAULT)
  set(CMAKE_INSTALL_PREFIX /usr CACHE PATH "Install prefix" FORCE)
endif()
include(GNUInstallDirs)
# /lib/systemd/system under /usr (Debian 12's place for packaged units), else below the prefix.
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(ACTIOND_UNIT_DIR /lib/systemd/system)
else()
  set(ACTIOND_UNIT_DIR lib/systemd/system)
endif()

install(TARGETS actiond RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
foreach(src ${tool_srcs})
  get_filename_component(name ${src} NAME_WE)
  install(TARGETS actiond-${name} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endforeach()
install(FILES ${model_files} DESTINATION ${CMAKE_INSTALL_DATADIR}/actiond/models)
# The shipped config/actiond.toml is the dump of the defaults: input = "openni://", the event store
# in $STATE_DIRECTORY, the API on loopback without a token.
install(FILES config/actiond.toml DESTINATION ${CMAKE_INSTALL_FULL_SYSCONFDIR}/actiond)
install(FILES systemd/actiond.service DESTINATION ${ACTIOND_UNIT_DIR})
install(FILES packaging/sysusers.conf DESTINATION ${CMAKE_INSTALL_PREFIX}/lib/sysusers.d RENAME actiond.conf)
install(FILES packaging/tmpfiles.conf DESTINATION ${CMAKE_INSTALL_PREFIX}/lib/tmpfiles.d RENAME actiond.conf)
install(FILES README.md LICENSE packaging/copyright DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/docs FILES_MATCHING PATTERN "*.md" PATTERN "*.json")

set(CPACK_PACKAGE_NAME actiond)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "actiond maintainers <actiond@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "per-person action recognition daemon for RGB-D cameras")
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION "per-person action recognition daemon for RGB-D cameras
 actiond reads an RGB-D camera (OpenNI2) or a recording, finds and tracks the people in it,
 recognises what each one is doing from their 3D motion and publishes action events over
 REST, WebSocket, webhooks and MQTT, with a web view of what it sees.")
set(CPACK_PACKAGING_INSTALL_PREFIX ${CMAKE_INSTALL_PREFIX})
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)  # Depends from dpkg-shlibdeps on the installed programs
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "systemd")
set(CPACK_STRIP_FILES ON)
# The package's maintainer scripts, and the config marked as a conffile (an upgrade keeps local edits).
file(WRITE ${CMAKE_BINARY_DIR}/packaging/conffiles "${CMAKE_INSTALL_FULL_SYSCONFDIR}/actiond/actiond.toml\n")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA ${CMAKE_BINARY_DIR}/packaging/conffiles ${CMAKE_SOURCE_DIR}/packaging/postinst
    ${CMAKE_SOURCE_DIR}/packaging/prerm ${CMAKE_SOURCE_DIR}/packaging/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
include(CPack)
