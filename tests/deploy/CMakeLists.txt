# The deployment tests (label deploy, each run alone; not in sanitizer builds): the
# controller-only build in a clean folder, the Debian packages, the packaged controller
# driving the emulated arm, and the aarch64 cross build under qemu-user (skipped without one:
# scripts/cross-build aarch64 makes it; CI runs it first).
set(_deploy ${CMAKE_CURRENT_SOURCE_DIR})
set(ARMLAB_CROSS_BUILD_DIR ${PROJECT_SOURCE_DIR}/build-aarch64 CACHE PATH
    "The aarch64 cross build (scripts/cross-build aarch64) whose controller the qemu test runs")
add_test(NAME deploy_controller_only_build
         COMMAND ${_deploy}/controller_only_build.sh ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/controller-only)
add_test(NAME deploy_packages
         COMMAND ${_deploy}/packages.sh ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}
                 ${CMAKE_BINARY_DIR}/controller-only ${CMAKE_BINARY_DIR}/packages)
add_test(NAME deploy_package_drives_arm
         COMMAND ${_deploy}/package_drives_arm.sh ${CMAKE_BINARY_DIR} ${CMAKE_BINARY_DIR}/packages)
add_test(NAME deploy_qemu_controller
         COMMAND ${_deploy}/qemu_controller.sh ${CMAKE_BINARY_DIR} ${ARMLAB_CROSS_BUILD_DIR})
set_tests_properties(deploy_controller_only_build deploy_packages deploy_package_drives_arm
                     deploy_qemu_controller PROPERTIES LABELS deploy RUN_SERIAL TRUE TIMEOUT 900)
set_tests_properties(deploy_controller_only_build PROPERTIES FIXTURES_SETUP controller_only)
set_tests_properties(deploy_packages PROPERTIES FIXTURES_REQUIRED controller_only FIXTURES_SETUP packages)
set_tests_properties(deploy_package_drives_arm PROPERTIES FIXTURES_REQUIRED packages)
set_tests_properties(deploy_qemu_controller PROPERTIES SKIP_RETURN_CODE 77)
