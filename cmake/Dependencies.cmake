# Every dependency is a Debian package; README.md says why each one is here.
find_package(embree 3 REQUIRED)        # target `embree` (no namespace)
find_package(TBB REQUIRED)             # TBB::tbb
find_package(OpenEXR 3 REQUIRED)       # OpenEXR::OpenEXR
find_package(Imath 3 REQUIRED)         # Imath::Imath
find_package(glm REQUIRED)             # glm::glm
find_package(CLI11 REQUIRED)           # CLI11::CLI11
find_package(nlohmann_json 3 REQUIRED) # nlohmann_json::nlohmann_json
find_package(ZLIB REQUIRED)            # ZLIB::ZLIB
find_package(TinyGLTF REQUIRED)        # TinyGLTF::TinyGLTF (header <tiny_gltf.h>, shared library)
find_package(PkgConfig REQUIRED)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb) # PkgConfig::STB
pkg_check_modules(GIFLIB REQUIRED IMPORTED_TARGET libgif) # PkgConfig::GIFLIB (io/gif.h)
# cpp-httplib (serve/): declarations in httplib.h, code in libcpp-httplib.so; the target carries
# the -DCPPHTTPLIB_*_SUPPORT flags the library was built with (they change its ABI).
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib) # PkgConfig::HTTPLIB

# Debian's NIFTI CMake config is broken (points at files that do not exist): find it by hand.
find_path(NIFTI_INCLUDE_DIR nifti1_io.h PATH_SUFFIXES nifti REQUIRED)
find_library(NIFTI_LIBRARY niftiio REQUIRED)
find_library(ZNZ_LIBRARY znz REQUIRED)
add_library(dvrx_nifti INTERFACE)
target_include_directories(dvrx_nifti SYSTEM INTERFACE ${NIFTI_INCLUDE_DIR})
target_link_libraries(dvrx_nifti INTERFACE ${NIFTI_LIBRARY} ${ZNZ_LIBRARY} ZLIB::ZLIB m)

# Teem (NRRD): its CMake config imports a target with an install prefix that does not match
# Debian's layout; find header and library by hand.
find_path(TEEM_INCLUDE_DIR teem/nrrd.h REQUIRED)
find_library(TEEM_LIBRARY teem REQUIRED)
add_library(dvrx_teem INTERFACE)
target_include_directories(dvrx_teem SYSTEM INTERFACE ${TEEM_INCLUDE_DIR}/teem)
target_link_libraries(dvrx_teem INTERFACE ${TEEM_LIBRARY})

if(BUILD_TESTING)
    find_package(Catch2 2 REQUIRED)    # Catch2::Catch2WithMain
    include(Catch)
endif()

# MPI (mpi/, docs/distributed.md): optional. When Open MPI's C library is there (libopenmpi-dev)
# the dvrx command is built with it (DVRX_WITH_MPI) and `mpirun -np N dvrx render` renders
# data-parallel; otherwise the same command without it. The C API only.
find_package(MPI COMPONENTS C QUIET) # MPI::MPI_C
if(MPI_C_FOUND)
    message(STATUS "MPI ${MPI_C_VERSION}: dvrx is built with MPI (docs/distributed.md)")
else()
    message(STATUS "MPI not found: dvrx is built without MPI (libopenmpi-dev adds it)")
endif()
