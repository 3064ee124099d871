# `cpack -G DEB` (run in the build folder after building): one Debian
# package, vcore_<version>_<arch>.deb, holding what `cmake --install` puts
# under /usr: the libraries built, their headers, the CMake package
# (find_package(vcore)), vcore-sim and its share/vcore files.
# Runtime library dependencies come from dpkg-shlibdeps; the -dev packages
# a consumer's find_package(vcore) needs are listed per component built.
set(CPACK_PACKAGE_NAME "vcore")
set(CPACK_PACKAGE_VENDOR "vcore")
set(CPACK_PACKAGE_VERSION "${PROJECT_VERSION}")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_PACKAGE_CONTACT "vcore maintainers <vcore@localhost>")
set(CPACK_RESOURCE_FILE_LICENSE "${PROJECT_SOURCE_DIR}/LICENSE")
set(CPACK_PACKAGING_INSTALL_PREFIX "/usr")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION "libdevel")
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(_vcore_deb_depends libeigen3-dev libnlopt-dev libnlopt-cxx-dev liblbfgs-dev)
if(CHOLMOD_FOUND)
  list(APPEND _vcore_deb_depends libsuitesparse-dev)
endif()
if(TARGET vcore_octomap)
  list(APPEND _vcore_deb_depends liboctomap-dev)
endif()
if(TARGET vcore_sim)
  list(APPEND _vcore_deb_depends libfcl-dev libccd-dev libyaml-cpp-dev nlohmann-json3-dev)
endif()
if(TARGET vcore_dds)
  list(APPEND _vcore_deb_depends cyclonedds-dev)
endif()
string(REPLACE ";" ", " CPACK_DEBIAN_PACKAGE_DEPENDS "${_vcore_deb_depends}")
if(TARGET vcore-sim)
  # the plotting step of vcore-sim
  set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "python3, python3-matplotlib")
endif()
set(CPACK_GENERATOR "DEB")
include(CPack)
