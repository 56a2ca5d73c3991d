# A project outside panicle3d's build that uses the installed package as a user's would
# (the test Install.Consumer builds it against a fresh install of the build tree).
cmake_minimum_required(VERSION 3.25)
# C as well: the package's dependencies need it (see panicle3dConfig.cmake).
project(panicle3d_consumer LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(panicle3d REQUIRED)

add_executable(consumer main.cc)
target_link_libraries(consumer PRIVATE panicle3d::panicle3d)
# The version the package config reports, to compare with the one the libraries carry.
target_compile_definitions(consumer PRIVATE PANICLE3D_PACKAGE_VERSION="${panicle3d_VERSION}")
