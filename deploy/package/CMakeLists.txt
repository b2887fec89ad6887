# The Debian package (cmake --build build --target package): tissuetrack_<version>_amd64.deb with
# the files where Debian puts them (docs/deployment.md) and its dependencies from dpkg-shlibdeps.
#   /usr/bin/tissuetrack
#   /etc/tissuetrack/            editable configuration (conffiles); phantoms, labels, scenes and
#                                cameras are links into /usr/share/tissuetrack, so the one config
#                                directory the code reads stays whole
#   /usr/share/tissuetrack/      shipped phantoms, label models, simulated scenes, camera files
#   /usr/share/tissuetrack/security/make-pki.sh   the DDS Security PKI of an installation; it
#                                fills in /etc/tissuetrack/cyclonedds-security.xml (a conffile)
#   /var/lib/tissuetrack/        state and cache of the service (prepared models, run outputs)
#   /lib/systemd/system/tissuetrack-node.service, /etc/default/tissuetrack-node
#   /usr/lib/sysusers.d/tissuetrack.conf (the service's system user)
set(_tt_data_subdirs phantoms labels scenes cameras)

# Editable configuration: every file of config/ outside the shipped-data folders.
file(GLOB _tt_config_files LIST_DIRECTORIES false RELATIVE ${TT_CONFIG_DIR} CONFIGURE_DEPENDS
     ${TT_CONFIG_DIR}/* ${TT_CONFIG_DIR}/devices/*)
list(SORT _tt_config_files)
set(_tt_conffiles "")
foreach(f IN LISTS _tt_config_files)
  get_filename_component(_dir ${f} DIRECTORY)
  install(FILES ${TT_CONFIG_DIR}/${f} DESTINATION ${TT_INSTALL_CONFIG_DIR}/${_dir})
  string(APPEND _tt_conffiles "${TT_INSTALL_CONFIG_DIR}/${f}\n")
endforeach()
install(FILES ${TT_SOURCE_DIR}/deploy/systemd/tissuetrack-node.default DESTINATION /etc/default RENAME tissuetrack-node)
string(APPEND _tt_conffiles "/etc/default/tissuetrack-node\n")

foreach(d IN LISTS _tt_data_subdirs)
  install(DIRECTORY ${TT_CONFIG_DIR}/${d} DESTINATION ${TT_INSTALL_DATA_DIR})
  # Relative, so an unpacked package (dpkg-deb -x) is as whole as an installed one.
  set(_link ${CMAKE_CURRENT_BINARY_DIR}/links/${d})
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/links)
  file(CREATE_LINK ../../usr/share/tissuetrack/${d} ${_link} SYMBOLIC)
  install(FILES ${_link} DESTINATION ${TT_INSTALL_CONFIG_DIR})
endforeach()

install(PROGRAMS ${TT_SOURCE_DIR}/deploy/security/make-pki.sh DESTINATION ${TT_INSTALL_DATA_DIR}/security)
install(DIRECTORY DESTINATION ${TT_INSTALL_STATE_DIR})
install(FILES ${TT_SOURCE_DIR}/deploy/systemd/tissuetrack-node.service DESTINATION /lib/systemd/system)
install(FILES ${TT_SOURCE_DIR}/deploy/systemd/tissuetrack.sysusers DESTINATION /usr/lib/sysusers.d RENAME tissuetrack.conf)
install(FILES ${TT_SOURCE_DIR}/docs/deployment.md DESTINATION share/doc/tissuetrack)

file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/control/conffiles "${_tt_conffiles}")
file(COPY postinst prerm postrm DESTINATION ${CMAKE_CURRENT_BINARY_DIR}/control
     FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME tissuetrack)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_PACKAGE_DESCRIPTION "tissuetrack runs on an operating-room edge box: it tracks the soft tissue that a surgical robot's tool presses on with a finite-element model, estimates the tool force and its risk level, and publishes them over DDS to the surgical console.")
set(CPACK_PACKAGE_CONTACT "tissuetrack maintainers <tissuetrack@localhost>")
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)          # tissuetrack_<version>_amd64.deb
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)           # Depends from the libraries the binary links
set(CPACK_DEBIAN_PACKAGE_DEPENDS adduser)        # postinst's user where systemd-sysusers is absent (a chroot, a container)
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS openssl)     # make-pki.sh (DDS Security)
set(CPACK_DEBIAN_PACKAGE_GENERATE_SHLIBS OFF)
set(CPACK_PACKAGING_INSTALL_PREFIX ${TT_INSTALL_PREFIX})
set(CPACK_INSTALL_PREFIX ${TT_INSTALL_PREFIX})           # with CPACK_SET_DESTDIR, the prefix cpack installs under
set(CPACK_SET_DESTDIR ON)                        # /etc, /lib and /var land in the package, not on this machine
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    ${CMAKE_CURRENT_BINARY_DIR}/control/conffiles
    ${CMAKE_CURRENT_BINARY_DIR}/control/postinst
    ${CMAKE_CURRENT_BINARY_DIR}/control/prerm
    ${CMAKE_CURRENT_BINARY_DIR}/control/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
include(CPack)

if(TT_BUILD_TESTS)
  add_test(NAME package_deb COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test-package.sh ${CMAKE_CPACK_COMMAND} ${CMAKE_BINARY_DIR})
  set_tests_properties(package_deb PROPERTIES LABELS integration SKIP_RETURN_CODE 77 TIMEOUT 300)
endif()
