# Cross build for aarch64 (arm64) Debian: Debian's cross compiler (g++-aarch64-linux-gnu) and
# the arm64 libraries installed beside the native ones by multiarch
# (dpkg --add-architecture arm64; scripts/setup --cross aarch64). protoc stays native.
# Used by scripts/cross-build aarch64 with ARMLAB_COMPONENTS=controller.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
# find_library and find_package look in /usr/lib/aarch64-linux-gnu (and its cmake/), never
# in the native /usr/lib/x86_64-linux-gnu.
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)
set(CMAKE_IGNORE_PATH /usr/lib/x86_64-linux-gnu /usr/lib/x86_64-linux-gnu/cmake)
list(APPEND CMAKE_IGNORE_PREFIX_PATH /usr/lib/x86_64-linux-gnu)
# pkg-config (FindOpenSSL's hints) reads the arm64 .pc files.
set(ENV{PKG_CONFIG_LIBDIR} /usr/lib/aarch64-linux-gnu/pkgconfig:/usr/share/pkgconfig)
# libyaml-cpp-dev is not Multi-Arch: same in Debian 12, so its arm64 package cannot be
# installed next to the native one the full build needs: the cross build links the arm64
# library (libyaml-cpp0.7:arm64) with the native package's headers (the same 0.7.0 sources),
# through the config file in cmake/cross.
set(yaml-cpp_DIR ${CMAKE_CURRENT_LIST_DIR}/../cross CACHE PATH "yaml-cpp for the cross build")
# Programs run on the build machine (protoc); libraries and headers are the target's.
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
