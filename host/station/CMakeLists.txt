# armlab::host_station: the control station (src/, web/): armlab-host station serves the page
# and its API over HTTP (cpp-httplib, Debian's compiled library). The page's files and the
# npm packages it uses (uPlot, and three.js for the 3D view: its ES module build, which
# imports three.core.js beside it; scripts/setup installs them into web/node_modules) are
# built into the binary.
# GLOBAL: code that includes httplib.h must see the same -DCPPHTTPLIB_*_SUPPORT flags that
# the library was built with (they change its classes' layout); the tests link it too.
pkg_check_modules(ARMLAB_HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)
set(_web ${CMAKE_CURRENT_SOURCE_DIR}/web)
set(ARMLAB_STATION_ASSETS
    "/index.html=${_web}/index.html"
    "/station.js=${_web}/station.js"
    "/controls.js=${_web}/controls.js"
    "/views.js=${_web}/views.js"
    "/labels.js=${_web}/labels.js"
    "/plots.js=${_web}/plots.js"
    "/guide.js=${_web}/guide.js"
    "/contest.js=${_web}/contest.js"
    "/view3d.js=${_web}/view3d.js"
    "/station.css=${_web}/station.css"
    "/uPlot.iife.min.js=${_web}/node_modules/uplot/dist/uPlot.iife.min.js"
    "/uPlot.min.css=${_web}/node_modules/uplot/dist/uPlot.min.css"
    "/three.module.js=${_web}/node_modules/three/build/three.module.js"
    "/three.core.js=${_web}/node_modules/three/build/three.core.js")
set(_asset_files "")
foreach(_a IN LISTS ARMLAB_STATION_ASSETS)
  string(REGEX REPLACE "^[^=]*=" "" _f "${_a}")
  list(APPEND _asset_files "${_f}")
endforeach()
set(_assets_cpp ${CMAKE_CURRENT_BINARY_DIR}/station_assets.cpp)
string(REPLACE ";" "|" _assets_arg "${ARMLAB_STATION_ASSETS}")
add_custom_command(OUTPUT ${_assets_cpp}
                   COMMAND ${CMAKE_COMMAND} -DOUTPUT=${_assets_cpp} "-DASSETS=${_assets_arg}"
                           -P ${PROJECT_SOURCE_DIR}/cmake/embed_assets.cmake
                   DEPENDS ${_asset_files} ${PROJECT_SOURCE_DIR}/cmake/embed_assets.cmake
                   COMMENT "Building the station's page into the binary" VERBATIM)
add_library(armlab_host_station src/station.cpp src/views.cpp src/jobs.cpp src/commands.cpp src/worker.cpp
            src/http.cpp src/http_server.cpp src/gate.cpp src/rules.cpp ${_assets_cpp})
add_library(armlab::host_station ALIAS armlab_host_station)
target_include_directories(armlab_host_station PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(armlab_host_station PUBLIC armlab::host_ops armlab::host_clients armlab::common
                      PRIVATE armlab::host_task armlab::host_score armlab::host_vision armlab::host_motion
                              armlab::kinematics armlab::proto armlab::options PkgConfig::ARMLAB_HTTPLIB
                              nlohmann_json::nlohmann_json spdlog::spdlog Threads::Threads)
