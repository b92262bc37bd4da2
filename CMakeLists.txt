cmake_minimum_required(VERSION 3.25)
project(dvrx VERSION 0.1.0 DESCRIPTION "Data-level comparison of direct volume rendering algorithms"
        LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Position-independent code everywhere, so that the Python module (a shared object) can link the
# same static libraries as the dvrx command.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(DVRX_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(DVRX_TSAN "Build with ThreadSanitizer" OFF)
option(DVRX_WERROR "Treat warnings as errors" OFF)
option(DVRX_FUZZ "Build the libFuzzer targets in fuzz/ (clang; the \"fuzz\" preset)" OFF)
include(CTest) # provides BUILD_TESTING

include(cmake/Dependencies.cmake)
include(cmake/Warnings.cmake)

# The binary lands at build/dvrx (or <preset build dir>/dvrx).
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

add_subdirectory(core)
add_subdirectory(io)
add_subdirectory(raycast)
add_subdirectory(projection)
add_subdirectory(renderers)
add_subdirectory(crossval)
add_subdirectory(mpi)
add_subdirectory(report)
add_subdirectory(bench)
add_subdirectory(sweep)
add_subdirectory(serve)
add_subdirectory(apps)
# The Python module (python/, `make python`): built when pybind11 and Python's headers are there.
add_subdirectory(python)
if(BUILD_TESTING)
    add_subdirectory(tests)
endif()
# Also instruments every dvrx library for libFuzzer (see fuzz/CMakeLists.txt).
if(DVRX_FUZZ)
    add_subdirectory(fuzz)
endif()
