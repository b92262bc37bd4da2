# dvrx::mpi — data-parallel rendering: the k-d decomposition (always) and, when MPI was found,
# the MPI session, error agreement and compositing over ranks (docs/distributed.md), and the
# sweep's items spread over ranks (mpi/sweep_items.h, docs/sweep.md).
file(GLOB DVRX_MPI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(dvrx_mpi STATIC ${DVRX_MPI_SOURCES})
add_library(dvrx::mpi ALIAS dvrx_mpi)
target_link_libraries(dvrx_mpi PUBLIC dvrx::core dvrx::sweep dvrx_options)
if(MPI_C_FOUND)
    target_link_libraries(dvrx_mpi PUBLIC MPI::MPI_C)
    target_compile_definitions(dvrx_mpi PUBLIC DVRX_WITH_MPI)
    # The C API only: no MPI C++ bindings (mpi.h would pull them into a C++ file).
    target_compile_definitions(dvrx_mpi PRIVATE OMPI_SKIP_MPICXX MPICH_SKIP_MPICXX)
endif()
