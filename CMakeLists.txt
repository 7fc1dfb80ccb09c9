cmake_minimum_required(VERSION 3.22)
project(rilievo VERSION 0.1.0 LANGUAGES CXX)

# CGAL looks for Boost; newer CMake has dropped FindBoost in favour of Boost's own package.
if(POLICY CMP0167)
  cmake_policy(SET CMP0167 NEW)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(RILIEVO_BUILD_TESTS "Build the GoogleTest suite" ON)
option(RILIEVO_BUILD_PYTHON "Build the Python module and the Blender add-on package" ON)
option(RILIEVO_BUILD_FUZZERS "Build the libFuzzer targets (needs clang)" OFF)
# The wheel (pyproject.toml, scikit-build-core): only the module and the CLI, installed into the
# `rilievo` package. They link Debian's shared libraries as every build does (its static archives
# are built as PIE, not PIC, and cannot go into a module); auditwheel vendors them.
option(RILIEVO_WHEEL "Build and install the Python package's module and CLI only (scikit-build-core sets it)" OFF)
if(RILIEVO_WHEEL)
  set(RILIEVO_BUILD_TESTS OFF CACHE BOOL "" FORCE)
endif()
set(RILIEVO_SANITIZE "" CACHE STRING "Sanitizers for every target, e.g. address,undefined (use a build directory of its own)")

if(RILIEVO_SANITIZE)
  add_compile_options(-fsanitize=${RILIEVO_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${RILIEVO_SANITIZE})
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    # Third-party headers' known reports, kept out of the build (the list says why each is there).
    add_compile_options(-fsanitize-ignorelist=${CMAKE_CURRENT_SOURCE_DIR}/tests/native/ubsan_ignorelist.txt)
  endif()
endif()
if(RILIEVO_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "the fuzzers need clang: configure with CXX=clang++ (apt-get install clang libclang-rt-14-dev)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)  # coverage for libFuzzer in every library
endif()

# Every dependency comes from Debian's packages; when one is missing, name the package to install.
macro(rilievo_require name debian_package)
  find_package(${name} ${ARGN} QUIET)
  if(NOT ${name}_FOUND)
    message(FATAL_ERROR "Rilievo needs ${name}: install it with `apt-get install ${debian_package}` "
                        "(or run scripts/deps.sh, which installs everything).")
  endif()
  message(STATUS "Found ${name} ${${name}_VERSION}")
endmacro()

rilievo_require(Eigen3 libeigen3-dev 3.3 NO_MODULE)
rilievo_require(OpenMesh libopenmesh-dev)
rilievo_require(CGAL libcgal-dev)
# CGAL's box intersection on both cores (the kept solid's last self-intersection check).
rilievo_require(TBB libtbb-dev CONFIG)
include(CGAL_TBB_support)
rilievo_require(nlohmann_json nlohmann-json3-dev 3)
rilievo_require(CLI11 libcli11-dev)
rilievo_require(PNG libpng-dev)
# The solid that keeps the undercuts is a level set (OpenVDB); the 3MF writer is lib3mf's.
list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
rilievo_require(OpenVDB libopenvdb-dev)
# The kept solid's voxel surface is simplified by meshoptimizer's edge collapse.
rilievo_require(meshoptimizer libmeshoptimizer-dev CONFIG)
# lib3mf's pkg-config file asks for libzip's development files too, which its library does not
# need: its header and library are looked for directly.
find_path(LIB3MF_INCLUDE_DIR Model/COM/NMR_DLLInterfaces.h PATH_SUFFIXES lib3mf)
find_library(LIB3MF_LIBRARY 3MF)
if(NOT LIB3MF_INCLUDE_DIR OR NOT LIB3MF_LIBRARY)
  message(FATAL_ERROR "Rilievo needs lib3mf: install it with `apt-get install lib3mf-dev` "
                      "(or run scripts/deps.sh, which installs everything).")
endif()
message(STATUS "Found lib3mf: ${LIB3MF_LIBRARY}")
add_library(rilievo_lib3mf INTERFACE)
target_include_directories(rilievo_lib3mf INTERFACE ${LIB3MF_INCLUDE_DIR})
target_link_libraries(rilievo_lib3mf INTERFACE ${LIB3MF_LIBRARY})
find_package(Threads REQUIRED)
# OpenMP spreads the enhancement's per-vertex and per-face loops over the cores. GCC brings
# it; clang (the sanitizer build) needs libomp, and without it those loops run on one core.
find_package(OpenMP COMPONENTS CXX QUIET)

# SuiteSparse 5 ships no CMake package: look for CHOLMOD's header and library directly.
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse)
find_library(CHOLMOD_LIBRARY cholmod)
find_library(SUITESPARSE_CONFIG_LIBRARY suitesparseconfig)
if(NOT CHOLMOD_INCLUDE_DIR OR NOT CHOLMOD_LIBRARY OR NOT SUITESPARSE_CONFIG_LIBRARY)
  message(FATAL_ERROR "Rilievo needs CHOLMOD (SuiteSparse): install it with `apt-get install libsuitesparse-dev` "
                      "(or run scripts/deps.sh, which installs everything).")
endif()
message(STATUS "Found CHOLMOD: ${CHOLMOD_LIBRARY}")
add_library(rilievo_cholmod INTERFACE)
target_include_directories(rilievo_cholmod INTERFACE ${CHOLMOD_INCLUDE_DIR})
target_link_libraries(rilievo_cholmod INTERFACE ${CHOLMOD_LIBRARY} ${SUITESPARSE_CONFIG_LIBRARY})

if(RILIEVO_BUILD_PYTHON)
  # The module is built for the Python it is given: scripts/build.sh gives Debian's 3.11 (the
  # Python of Blender 3.4 and 4.2–5.0), scikit-build-core each wheel's own (3.11, 3.13: 5.1+).
  set(PYBIND11_FINDPYTHON ON)
  find_package(Python 3.11 QUIET COMPONENTS Interpreter Development.Module)
  if(NOT Python_FOUND)
    message(FATAL_ERROR "Rilievo's Python module needs the headers of Python 3.11 or newer: install them with "
                        "`apt-get install python3-dev` (or configure with -DRILIEVO_BUILD_PYTHON=OFF).")
  endif()
  message(STATUS "The module is for Python ${Python_VERSION} (${Python_EXECUTABLE})")
  rilievo_require(pybind11 pybind11-dev CONFIG)
endif()

add_subdirectory(native)
if(RILIEVO_BUILD_PYTHON AND NOT RILIEVO_WHEEL)
  add_subdirectory(addon)
endif()


if(RILIEVO_BUILD_TESTS)
  rilievo_require(GTest libgtest-dev)
  enable_testing()
  add_subdirectory(tests)
endif()
if(RILIEVO_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
