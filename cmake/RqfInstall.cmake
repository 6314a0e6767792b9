# cmake --install build [--prefix DIR]: the programs into bin/, the learning core as a CMake package
# (find_package(rqf) gives rqf::core: the Q-functionals, the relational graph and the TD updates, on Eigen), and
# the configs, XML profiles and the Ant model into share/rqf/. An installed rqf-launch starts the rqf-learner and
# rqf-actor beside it; an installed actor reads share/rqf/assets/ant.xml (common/process/executable_dir.h).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

foreach(program rqf-learner rqf-actor rqf-launch rqf-train rqf-record rqf-replay rqf-ctl rqf-detect-eval rqf-export rqf-render)
  if(TARGET ${program})
    install(TARGETS ${program} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()
endforeach()

# rqf::core. Its users compile Eigen's templates with the same settings as the library: the BLAS route and,
# with RQF_NATIVE, the same -march (Eigen's alignment differs between AVX2 and AVX-512 builds).
set_target_properties(rqf_core PROPERTIES EXPORT_NAME core)
target_include_directories(rqf_core INTERFACE $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/rqf>)
if(RQF_OPENBLAS)
  target_compile_definitions(rqf_core INTERFACE $<INSTALL_INTERFACE:EIGEN_USE_BLAS>)
endif()
if(RQF_NATIVE)
  target_compile_options(rqf_core INTERFACE $<INSTALL_INTERFACE:-march=native>)
endif()
install(TARGETS rqf_core EXPORT rqfTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/common/learning DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/rqf/common
        FILES_MATCHING PATTERN "*.h")
install(FILES ${PROJECT_SOURCE_DIR}/common/eigen_types.h ${PROJECT_SOURCE_DIR}/common/rng.h
              ${PROJECT_SOURCE_DIR}/common/thread_pool.h ${PROJECT_SOURCE_DIR}/common/blas_threads.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/rqf/common)
install(EXPORT rqfTargets NAMESPACE rqf:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/rqf)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/rqfConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/rqfConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/rqf)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/rqfConfigVersion.cmake VERSION ${PROJECT_VERSION}
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/rqfConfig.cmake ${PROJECT_BINARY_DIR}/rqfConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/rqf)

install(DIRECTORY ${PROJECT_SOURCE_DIR}/configs/ DESTINATION ${CMAKE_INSTALL_DATADIR}/rqf/configs)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/deploy/profiles/ DESTINATION ${CMAKE_INSTALL_DATADIR}/rqf/profiles)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/actor/assets/ DESTINATION ${CMAKE_INSTALL_DATADIR}/rqf/assets)

# Multi-host deployment: the discovery server's wrapper into libexec/rqf/, and the systemd units with this prefix's
# paths written in (at install time: cmake/RqfInstallUnits.cmake) into share/rqf/systemd/.
install(PROGRAMS ${PROJECT_SOURCE_DIR}/deploy/run-discovery-server.sh DESTINATION ${CMAKE_INSTALL_LIBEXECDIR}/rqf)
install(CODE "
  set(RQF_SOURCE_DIR \"${PROJECT_SOURCE_DIR}\")
  set(RQF_REL_BINDIR \"${CMAKE_INSTALL_BINDIR}\")
  set(RQF_REL_LIBEXECDIR \"${CMAKE_INSTALL_LIBEXECDIR}\")
  set(RQF_REL_DATADIR \"${CMAKE_INSTALL_DATADIR}\")
  include(\"${PROJECT_SOURCE_DIR}/cmake/RqfInstallUnits.cmake\")
")
