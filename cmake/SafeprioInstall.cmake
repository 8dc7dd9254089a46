# What `cmake --install build --prefix P` puts under P, the CMake package that
# find_package(safeprio) reads, and the Debian packages CPack builds:
#
#   P/bin/safeprio                       component runtime  (package safeprio)
#   P/share/safeprio/{robots,scenarios,baselines,schemas}   runtime
#   P/lib/libsafeprio_*.a                component dev      (package safeprio-dev)
#   P/include/safeprio/...                dev
#   P/lib/cmake/safeprio/                 dev: safeprio::optimize, control,
#                                         engine (+ engine_<concern>), reports
#   P/lib/python3/dist-packages/safeprio/ component python (package python3-safeprio;
#                                         python/CMakeLists.txt: SAFEPRIO_PYTHON_INSTALL_DIR)
#
# The executable finds share/safeprio relative to its own location
# (cli/assets.cpp), so the prefix can be moved. The build tree mirrors that
# layout: build/share/safeprio links to the source tree's assets.
include(CMakePackageConfigHelpers)

set(SAFEPRIO_DATA_SUBDIR ${CMAKE_INSTALL_DATADIR}/safeprio)
set(SAFEPRIO_CMAKE_SUBDIR ${CMAKE_INSTALL_LIBDIR}/cmake/safeprio)
set(SAFEPRIO_ASSET_DIRS robots scenarios baselines schemas)

# The build tree's share/safeprio, beside build/bin.
file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/${SAFEPRIO_DATA_SUBDIR})
foreach(dir ${SAFEPRIO_ASSET_DIRS})
  set(link ${PROJECT_BINARY_DIR}/${SAFEPRIO_DATA_SUBDIR}/${dir})
  if(NOT EXISTS ${link})
    file(CREATE_LINK ${PROJECT_SOURCE_DIR}/assets/${dir} ${link} SYMBOLIC)
  endif()
endforeach()

install(TARGETS safeprio RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)
foreach(dir ${SAFEPRIO_ASSET_DIRS})
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/assets/${dir} DESTINATION ${SAFEPRIO_DATA_SUBDIR} COMPONENT runtime)
endforeach()

get_property(safeprio_targets GLOBAL PROPERTY SAFEPRIO_INSTALL_TARGETS)
get_property(safeprio_headers GLOBAL PROPERTY SAFEPRIO_INSTALL_HEADERS)
install(TARGETS ${safeprio_targets} EXPORT safeprioTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
foreach(dir ${safeprio_headers})
  install(DIRECTORY ${dir}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT dev)
endforeach()
install(EXPORT safeprioTargets NAMESPACE safeprio:: DESTINATION ${SAFEPRIO_CMAKE_SUBDIR} COMPONENT dev)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/safeprioConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/package/safeprioConfig.cmake
                              INSTALL_DESTINATION ${SAFEPRIO_CMAKE_SUBDIR}
                              PATH_VARS SAFEPRIO_DATA_SUBDIR)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/package/safeprioConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/package/safeprioConfig.cmake
              ${PROJECT_BINARY_DIR}/package/safeprioConfigVersion.cmake
        DESTINATION ${SAFEPRIO_CMAKE_SUBDIR} COMPONENT dev)

# Debian packages: `cpack --config build/CPackConfig.cmake -G DEB`.
set(CPACK_PACKAGE_NAME safeprio)
set(CPACK_PACKAGE_VENDOR "safeprio")
set(CPACK_PACKAGE_CONTACT "safeprio maintainers <safeprio@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL runtime dev)
if(SAFEPRIO_HAVE_PYTHON)
  list(APPEND CPACK_COMPONENTS_ALL python)
endif()
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_NAME safeprio)
set(CPACK_DEBIAN_DEV_PACKAGE_NAME safeprio-dev)
# The executable's shared libraries (Bullet, urdfdom, assimp, OpenCV, TBB,
# NLopt, yaml-cpp, MPI) are found by dpkg-shlibdeps; the fonts are data.
set(CPACK_DEBIAN_RUNTIME_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_DEPENDS "fonts-dejavu-core")
# Building against the static libraries needs the headers of every dependency
# that safeprioConfig.cmake looks for (the -dev packages of ci/install-deps.sh).
set(safeprio_dev_depends
    "safeprio (= ${PROJECT_VERSION})" cmake pkg-config libeigen3-dev libnlopt-dev libnlopt-cxx-dev
    libbullet-dev liburdfdom-dev liburdfdom-headers-dev libassimp-dev libopencv-dev nlohmann-json3-dev
    libyaml-cpp-dev libtbb-dev)
if(SAFEPRIO_HAVE_MPI)
  list(APPEND safeprio_dev_depends libopenmpi-dev)
endif()
list(JOIN safeprio_dev_depends ", " CPACK_DEBIAN_DEV_PACKAGE_DEPENDS)
# python3-safeprio: the Python package (python/), for the interpreter it was
# built against; the bundled assets come with the safeprio package.
if(SAFEPRIO_HAVE_PYTHON)
  set(CPACK_DEBIAN_PYTHON_PACKAGE_NAME python3-safeprio)
  set(CPACK_DEBIAN_PYTHON_PACKAGE_SECTION python)
  set(CPACK_DEBIAN_PYTHON_PACKAGE_SHLIBDEPS ON)
  set(CPACK_DEBIAN_PYTHON_PACKAGE_DEPENDS
      "safeprio (= ${PROJECT_VERSION}), ${SAFEPRIO_PYTHON_DEPENDS}, python3-numpy")
  set(CPACK_COMPONENT_PYTHON_DESCRIPTION "safeprio's Python package: import safeprio")
endif()
include(CPack)
