# Debian packages with CPack, one per install component (cmake/MagcalInstall.cmake):
#   magcal-server         server component: the service, its models, unit, /etc/default/magcal
#   magcal-client         client component: the magcal CLI and libmagcal-client.so.SOVERSION
#   libmagcal-client-dev  dev component: headers, static library, CMake and pkg-config files
# Configure with -DCMAKE_INSTALL_PREFIX=/usr (GNUInstallDirs then picks the multiarch
# libdir, and the unit's ExecStart names /usr/bin), build, then `cpack -G DEB` in the
# build tree; deploy/package-check.sh does all of it and installs the result.
#
# Why CPack and not debhelper: the packages are cut along install components that CMake
# already knows, the versions come from project(VERSION) with no second changelog to keep
# in step, and a build tree makes them in one command. dpkg-shlibdeps still declares the
# run-time dependencies from the libraries the ELF files link, as debhelper would.
if(NOT CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  message(STATUS "Debian packages (cpack -G DEB) want -DCMAKE_INSTALL_PREFIX=/usr; "
                 "this tree installs to ${CMAKE_INSTALL_PREFIX}")
endif()

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME magcal)
set(CPACK_PACKAGE_VENDOR "magcal")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "magcal maintainers <magcal@localhost>")
# Debian's synopsis line: CPack 3.25 takes it from here for every package, and the
# components' descriptions below are the extended descriptions.
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "magcal: calibration service for three-axis magnetometers")
set(CPACK_PACKAGING_INSTALL_PREFIX ${CMAKE_INSTALL_PREFIX})
set(CPACK_PACKAGE_DIRECTORY ${PROJECT_BINARY_DIR}/packages)
set(CPACK_WARN_ON_ABSOLUTE_INSTALL_DESTINATION OFF)
set(CPACK_STRIP_FILES ON)  # the packages carry no debug information

set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL server client dev)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_RELEASE 1)
set(_magcal_deb_version ${PROJECT_VERSION}-${CPACK_DEBIAN_PACKAGE_RELEASE})
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
# magcal-client's shlibs file, so that packages built against libmagcal-client.so get
# their dependency on magcal-client from dpkg-shlibdeps too.
set(CPACK_DEBIAN_PACKAGE_GENERATE_SHLIBS ON)
set(CPACK_DEBIAN_PACKAGE_GENERATE_SHLIBS_POLICY ">=")

set(CPACK_DEBIAN_SERVER_PACKAGE_NAME magcal-server)
set(CPACK_DEBIAN_SERVER_PACKAGE_SECTION net)
set(CPACK_DEBIAN_SERVER_PACKAGE_DEPENDS "passwd")
set(CPACK_DEBIAN_SERVER_PACKAGE_CONTROL_EXTRA
  ${PROJECT_SOURCE_DIR}/deploy/debian/magcal-server/postinst
  ${PROJECT_SOURCE_DIR}/deploy/debian/magcal-server/prerm
  ${PROJECT_SOURCE_DIR}/deploy/debian/magcal-server/postrm
  ${PROJECT_SOURCE_DIR}/deploy/debian/magcal-server/conffiles)
set(CPACK_COMPONENT_SERVER_DESCRIPTION
"magcal-server takes site position, date and raw turntable samples of a
magnetometer, computes the IGRF-14 reference field, fits the 12-parameter
sensor error model, judges it against quality gates and keeps a versioned
parameter set per serial number in SQLite. Production stations download the
parameters over HTTP. The package runs it as the systemd unit
magcal-server.service under the system user magcal, state in /var/lib/magcal,
settings in /etc/default/magcal.")

set(CPACK_DEBIAN_CLIENT_PACKAGE_NAME magcal-client)
set(CPACK_DEBIAN_CLIENT_PACKAGE_SECTION utils)
set(CPACK_COMPONENT_CLIENT_DESCRIPTION
"The magcal command submits magnetometer calibrations to a magcal server, fetches
and caches parameter sets (verified by their digest) and applies them to raw
readings; libmagcal-client.so offers the same client as a library, for station
programs.")

set(CPACK_DEBIAN_DEV_PACKAGE_NAME libmagcal-client-dev)
set(CPACK_DEBIAN_DEV_PACKAGE_SECTION libdevel)
set(CPACK_DEBIAN_DEV_PACKAGE_ARCHITECTURE_INDEPENDENT OFF)
# The headers include Eigen and nlohmann-json; the static library links cpp-httplib,
# libcrypto and zlib (the shared one brings those itself).
set(CPACK_DEBIAN_DEV_PACKAGE_DEPENDS
  "magcal-client (= ${_magcal_deb_version}), libeigen3-dev (>= 3.4), nlohmann-json3-dev (>= 3.11), libcpp-httplib-dev, libssl-dev, zlib1g-dev")
set(CPACK_COMPONENT_DEV_DESCRIPTION
"Headers, the static library libmagcal-client.a, the CMake package
(find_package(magcal CONFIG REQUIRED COMPONENTS client) gives magcal::client)
and the pkg-config file magcal-client.pc.")

include(CPack)
