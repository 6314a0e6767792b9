# Run by cmake --install (install(CODE) in RqfInstall.cmake): writes the systemd units and rqf.env.example of
# deploy/systemd/ into share/rqf/systemd/ with the install prefix's paths in them. It runs at install time because
# `cmake --install --prefix DIR` chooses the prefix then, not when the build was configured.
#
# In: RQF_SOURCE_DIR, RQF_REL_BINDIR, RQF_REL_LIBEXECDIR, RQF_REL_DATADIR (GNUInstallDirs' relative dirs);
# CMAKE_INSTALL_PREFIX and DESTDIR as cmake --install sets them.
function(rqf_install_path relative out)
  if(IS_ABSOLUTE "${relative}")
    set(${out} "${relative}" PARENT_SCOPE)
  else()
    set(${out} "${CMAKE_INSTALL_PREFIX}/${relative}" PARENT_SCOPE)
  endif()
endfunction()

rqf_install_path("${RQF_REL_BINDIR}" RQF_BINDIR)
rqf_install_path("${RQF_REL_LIBEXECDIR}/rqf" RQF_LIBEXECDIR)
rqf_install_path("${RQF_REL_DATADIR}/rqf" RQF_DATADIR)
set(destination "$ENV{DESTDIR}${RQF_DATADIR}/systemd")
foreach(unit rqf-learner.service rqf-actor@.service rqf-discovery.service rqf.env.example)
  message(STATUS "Installing: ${destination}/${unit}")
  configure_file("${RQF_SOURCE_DIR}/deploy/systemd/${unit}.in" "${destination}/${unit}" @ONLY)
endforeach()
