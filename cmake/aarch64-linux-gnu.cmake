# Cross build for the robot's computer, a Raspberry Pi 5 (Cortex-A76, arm64), from a
# Debian 12 amd64 host with crossbuild-essential-arm64 and the :arm64 -dev packages of
# tools/debian-packages-arm64.txt (make cross-arm64 installs them).
#
#   cmake -S . -B build-arm64 -DCMAKE_TOOLCHAIN_FILE=cmake/aarch64-linux-gnu.cmake
#
# ctest in that tree runs every test under qemu-user (CMAKE_CROSSCOMPILING_EMULATOR).
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)

set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_C_FLAGS_INIT "-mcpu=cortex-a76")

# The libraries are Debian's multiarch arm64 packages, not a separate sysroot: headers
# are shared in /usr/include, libraries and .pc files live under the triplet.
# Concurrency Kit is the exception: tools/deps-arm64.sh unpacks it into the build tree
# (Debian 12's libck0 cannot be installed for two architectures at once).
# The first reading (the project's, not a try_compile's scratch tree) names the
# directory; later readings in the same cmake process keep it.
if(NOT DEFINED ENV{AALR_CK_ARM64})
  set(ENV{AALR_CK_ARM64} "${CMAKE_BINARY_DIR}/ck-arm64")
endif()
set(ENV{PKG_CONFIG_LIBDIR}
    "$ENV{AALR_CK_ARM64}/usr/lib/aarch64-linux-gnu/pkgconfig:/usr/lib/aarch64-linux-gnu/pkgconfig:/usr/share/pkgconfig")
set(ENV{PKG_CONFIG_PATH} "")
set(ENV{PKG_CONFIG_SYSROOT_DIR} "")

# Never pick up an amd64 library by accident; programs (sh, clang) come from the host.
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH /usr/aarch64-linux-gnu /)

# The arm64 programs find their loader and libraries in the host's multiarch
# directories (libc6:arm64 and the :arm64 packages), qemu's default root "/". Not
# -L /usr/aarch64-linux-gnu (the cross toolchain's libc): under Debian 12's qemu 7.2
# a program's first pthread_create() never returns with it.
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64-static;-cpu;cortex-a76)
