# cmake --install BUILD --prefix P: the jamflow binary (bin/) and its figure script (share/jamflow/scripts/), the
# library (lib/; in the portable build one copy per x86-64 level, the baseline in lib/ and the others in
# lib/glibc-hwcaps/<level>/), the headers (include/jamflow/...) and a CMake package: find_package(jamflow) gives
# the target jamflow::jamflow.
include(CMakePackageConfigHelpers)
set(JAMFLOW_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/jamflow)

install(TARGETS jamflow RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# The figures of `jamflow study` (found from the binary's location: ../share/jamflow/scripts/figures.py).
install(PROGRAMS ${PROJECT_SOURCE_DIR}/scripts/figures.py DESTINATION ${CMAKE_INSTALL_DATADIR}/jamflow/scripts)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/src/jamflow DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        FILES_MATCHING PATTERN "*.hpp")

if(JAMFLOW_PORTABLE)
  # The baseline copy is the exported target; the others sit where the loader looks for them (same soname).
  set_target_properties(${JAMFLOW_BASELINE_TARGET} PROPERTIES EXPORT_NAME jamflow)
  install(TARGETS ${JAMFLOW_BASELINE_TARGET} EXPORT jamflowTargets
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  foreach(t IN LISTS JAMFLOW_VARIANT_TARGETS)
    if(NOT t STREQUAL JAMFLOW_BASELINE_TARGET)
      get_target_property(level ${t} JAMFLOW_LEVEL)
      install(TARGETS ${t} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/glibc-hwcaps/${level} NAMELINK_SKIP)
    endif()
  endforeach()
else()
  # The static layers, and jamflow::jamflow (all of them, with this build's -march).
  set(layer_targets "")
  foreach(layer IN LISTS JAMFLOW_LAYERS)
    set_target_properties(jamflow_${layer} PROPERTIES EXPORT_NAME ${layer})
    list(APPEND layer_targets jamflow_${layer})
  endforeach()
  set_target_properties(jamflow_core PROPERTIES EXPORT_NAME jamflow)
  install(TARGETS ${layer_targets} jamflow_core EXPORT jamflowTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
endif()

install(EXPORT jamflowTargets NAMESPACE jamflow:: DESTINATION ${JAMFLOW_CMAKE_DIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/jamflowConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/jamflowConfig.cmake INSTALL_DESTINATION ${JAMFLOW_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/jamflowConfigVersion.cmake VERSION ${PROJECT_VERSION}
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/jamflowConfig.cmake ${PROJECT_BINARY_DIR}/jamflowConfigVersion.cmake
        DESTINATION ${JAMFLOW_CMAKE_DIR})
