# `make deb`: the Debian package armbench_<version>-1_<arch>.deb (CPack's DEB generator), for
# prefix /usr: the runtime component (bin/armbench, bin/armbench-server, share/armbench/models/,
# the Python module) and the service component (the systemd unit and its defaults file). The
# headers, libraries and CMake package (`development`) are for `make install`.

# CPack packs what is built: `make deb` builds first. (Otherwise it would build every target,
# the tests and benchmarks included, each time it packs.)
set(CMAKE_SKIP_INSTALL_ALL_DEPENDENCY ON)

# The service's files have absolute destinations, right for the package alone: they are excluded
# from a plain `cmake --install` (which must not write to /etc under another prefix).
install(FILES ${PROJECT_SOURCE_DIR}/deploy/systemd/armbench-server.service
        DESTINATION /lib/systemd/system COMPONENT service EXCLUDE_FROM_ALL)
install(FILES ${PROJECT_SOURCE_DIR}/deploy/systemd/armbench-server.default
        DESTINATION /etc/default RENAME armbench-server COMPONENT service EXCLUDE_FROM_ALL)

# The package depends on the libraries its binaries link (dpkg-shlibdeps finds them) and on what
# packages.txt's [run] group says the installed programs need beside them (gnuplot for the
# figures, the Python module's packages): that group is the one list.
set(ARMBENCH_PACKAGES_FILE ${PROJECT_SOURCE_DIR}/packages.txt)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${ARMBENCH_PACKAGES_FILE})
file(STRINGS ${ARMBENCH_PACKAGES_FILE} package_lines)
set(group "")
set(run_packages "")
foreach(line IN LISTS package_lines)
  if(line MATCHES "^\\[(.*)\\]$")
    set(group ${CMAKE_MATCH_1})
  elseif(group STREQUAL "run" AND line MATCHES "^([^# \t]+)")
    list(APPEND run_packages ${CMAKE_MATCH_1})
  endif()
endforeach()
if(NOT run_packages)
  message(FATAL_ERROR "packages.txt: no [run] group, which the Debian package depends on")
endif()
list(JOIN run_packages ", " CPACK_DEBIAN_PACKAGE_DEPENDS)

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME armbench)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "benchmark robust adaptive fault-tolerant controllers on faulty robot arms")
set(CPACK_PACKAGE_DESCRIPTION
    "armbench simulates robot arms with actuator faults (Bullet, URDF models) under robust\
 adaptive controllers, as a gRPC server (armbench-server, with a systemd unit) and its CLI\
 (armbench: runs, comparisons, studies, benchmark suites, figures) and Python module.")
set(ARMBENCH_PACKAGE_MAINTAINER "armbench maintainers <armbench@localhost>"
    CACHE STRING "the Debian package's Maintainer field")
set(CPACK_PACKAGE_CONTACT ${ARMBENCH_PACKAGE_MAINTAINER})
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_RELEASE 1)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL runtime service)
set(CPACK_COMPONENTS_GROUPING ALL_COMPONENTS_IN_ONE)
# The defaults file is a conffile (an upgrade keeps the operator's flags); the maintainer
# scripts tell systemd of the unit (deploy/debian/).
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    ${PROJECT_SOURCE_DIR}/deploy/debian/conffiles ${PROJECT_SOURCE_DIR}/deploy/debian/postinst
    ${PROJECT_SOURCE_DIR}/deploy/debian/prerm ${PROJECT_SOURCE_DIR}/deploy/debian/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
include(CPack)
