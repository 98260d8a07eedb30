# yaml-cpp for the aarch64 cross build (cmake/toolchains/aarch64-linux-gnu.cmake): the arm64
# shared library of libyaml-cpp0.7:arm64 with the native libyaml-cpp-dev's headers (the same
# version; the headers are architecture-independent).
find_library(ARMLAB_CROSS_YAML_CPP NAMES libyaml-cpp.so.0.7 yaml-cpp
             PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE} NO_DEFAULT_PATH REQUIRED)
if(NOT TARGET yaml-cpp)
  add_library(yaml-cpp SHARED IMPORTED)
  set_target_properties(yaml-cpp PROPERTIES IMPORTED_LOCATION ${ARMLAB_CROSS_YAML_CPP}
                                             INTERFACE_INCLUDE_DIRECTORIES /usr/include)
endif()
set(yaml-cpp_FOUND TRUE)
