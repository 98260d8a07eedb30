# Install rules and the Debian packages (CPack, DEB generator; scripts/package builds them):
# - armlab-controller: armlab-controller and armlab-dxl, /etc/armlab/rx200.yaml (a conffile),
#   the systemd unit, the U2D2 udev rule, and maintainer scripts (config/deploy/debian) that
#   add the service's system user to dialout, make its token and enable the service
#   without starting it;
# - armlab-host (the full build only): armlab-host, armlab-hil and the configuration files
#   under share/armlab/config (the programs find them there: common/config_dir.hpp);
# - python3-armlab (the full build only): the Python package python/armlab.
# Binaries are stripped; dependencies come from dpkg-shlibdeps (for a cross build, against
# the target architecture's libraries: scripts/package).
include(GNUInstallDirs)
set(_deploy ${PROJECT_SOURCE_DIR}/config/deploy)

install(TARGETS armlab-controller armlab-dxl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
        COMPONENT controller)
install(FILES ${PROJECT_SOURCE_DIR}/config/rx200.yaml DESTINATION /etc/armlab COMPONENT controller)
install(FILES ${_deploy}/armlab-controller.service DESTINATION /lib/systemd/system
        COMPONENT controller)
install(FILES ${_deploy}/99-armlab-u2d2.rules DESTINATION /lib/udev/rules.d COMPONENT controller)
# The packages: armlab-controller from a controller-only build (what runs on the companion
# computer, scripts/package), armlab-host from the full one.
set(ARMLAB_PACKAGE_COMPONENTS controller)
set(_installed controller)
if(ARMLAB_COMPONENTS STREQUAL "all")
  install(TARGETS armlab-host armlab-hil RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT host)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/config/ DESTINATION ${CMAKE_INSTALL_DATADIR}/armlab/config
          COMPONENT host PATTERN deploy EXCLUDE)
  set(ARMLAB_PACKAGE_COMPONENTS host)
  list(APPEND _installed host)
  # python3-armlab: the Python package (python/armlab and its generated message modules,
  # python/CMakeLists.txt) in Debian's path for every Python 3, and scripts/realsense-stream
  # as armlab-realsense-stream. Architecture all: no compiled code.
  set(_python_dir lib/python3/dist-packages/armlab)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/python/armlab/ DESTINATION ${_python_dir} COMPONENT python
          FILES_MATCHING PATTERN "*.py" PATTERN "py.typed" PATTERN "__pycache__" EXCLUDE)
  install(FILES ${ARMLAB_PYTHON_GENERATED} DESTINATION ${_python_dir}/_proto COMPONENT python)
  install(PROGRAMS ${PROJECT_SOURCE_DIR}/scripts/realsense-stream DESTINATION ${CMAKE_INSTALL_BINDIR}
          RENAME armlab-realsense-stream COMPONENT python)
  list(APPEND ARMLAB_PACKAGE_COMPONENTS python)
  set(_python_changelog ${CMAKE_BINARY_DIR}/deb/python3-armlab/changelog.Debian)
  set(ARMLAB_DEB_PACKAGE python3-armlab)
  configure_file(${_deploy}/debian/changelog.in ${_python_changelog} @ONLY)
  execute_process(COMMAND gzip -9nc ${_python_changelog} OUTPUT_FILE ${_python_changelog}.gz
                  COMMAND_ERROR_IS_FATAL ANY)
  install(FILES ${_deploy}/debian/copyright ${_python_changelog}.gz
          DESTINATION ${CMAKE_INSTALL_DATAROOTDIR}/doc/python3-armlab COMPONENT python)
endif()
# Each package's documentation: the copyright file, the README and a Debian changelog
# (config/deploy/debian/changelog.in, gzipped at configure time as Debian wants it).
foreach(component IN LISTS _installed)
  set(ARMLAB_DEB_PACKAGE armlab-${component})
  set(_changelog ${CMAKE_BINARY_DIR}/deb/${ARMLAB_DEB_PACKAGE}/changelog.Debian)
  configure_file(${_deploy}/debian/changelog.in ${_changelog} @ONLY)
  execute_process(COMMAND gzip -9nc ${_changelog} OUTPUT_FILE ${_changelog}.gz COMMAND_ERROR_IS_FATAL ANY)
  install(FILES ${_deploy}/debian/copyright ${PROJECT_SOURCE_DIR}/README.md ${_changelog}.gz
          DESTINATION ${CMAKE_INSTALL_DATAROOTDIR}/doc/${ARMLAB_DEB_PACKAGE} COMPONENT ${component})
endforeach()

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME armlab)
set(CPACK_PACKAGE_VENDOR armlab)
set(CPACK_PACKAGE_CONTACT "armlab maintainers <armlab@example.org>")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_COMPONENTS_ALL ${ARMLAB_PACKAGE_COMPONENTS})
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_RELEASE 1)
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
if(CMAKE_CROSSCOMPILING AND CMAKE_SYSTEM_PROCESSOR STREQUAL "aarch64")
  set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE arm64)
endif()

set(CPACK_DEBIAN_CONTROLLER_PACKAGE_NAME armlab-controller)
set(CPACK_DEBIAN_CONTROLLER_PACKAGE_DEPENDS "adduser, init-system-helpers (>= 1.54~)")
set(CPACK_DEBIAN_CONTROLLER_PACKAGE_CONTROL_EXTRA
    "${_deploy}/debian/conffiles;${_deploy}/debian/postinst;${_deploy}/debian/prerm;${_deploy}/debian/postrm")
set(CPACK_COMPONENT_CONTROLLER_DESCRIPTION
    "RX200 arm controller for the arm's companion computer
armlab-controller runs the Interbotix RX200's Dynamixel servos at a fixed
rate, executes joint trajectories within the arm's limits and takes
commands over TCP from authenticated clients; armlab-dxl diagnoses the
servo bus. Installs a systemd service (enabled, not started) and a udev
rule for the ROBOTIS U2D2.")
set(CPACK_DEBIAN_HOST_PACKAGE_NAME armlab-host)
set(CPACK_COMPONENT_HOST_DESCRIPTION
    "RX200 arm lab-PC programs and the emulated arm
armlab-host drives armlab-controller from the lab PC: kinematics,
planning, vision (AprilTag calibration, block detection), pick and place
and the contests. armlab-hil emulates the arm's servo bus and its
workspace with an RGB-D camera.")
set(CPACK_DEBIAN_PYTHON_PACKAGE_NAME python3-armlab)
set(CPACK_DEBIAN_PYTHON_PACKAGE_ARCHITECTURE all)
set(CPACK_DEBIAN_PYTHON_PACKAGE_SHLIBDEPS OFF)
set(CPACK_DEBIAN_PYTHON_PACKAGE_SECTION python)
set(CPACK_DEBIAN_PYTHON_PACKAGE_DEPENDS "python3 (>= 3.9), python3-protobuf, python3-numpy")
set(CPACK_COMPONENT_PYTHON_DESCRIPTION
    "RX200 arm lab Python clients
The armlab package for Python 3: clients of armlab-controller (joint
trajectories, gripper, state as numpy arrays), of armlab-hil's twin (its
ground truth, scenes and faults) and of the camera stream (RGB-D frames as
numpy arrays), and armlab-realsense-stream, which serves a RealSense
camera as that stream (it needs pyrealsense2, installed by the user).")
include(CPack)
