# dvrx::projection — object-order algorithms (proj-*). Depends on core only.
file(GLOB DVRX_PROJECTION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(dvrx_projection STATIC ${DVRX_PROJECTION_SOURCES})
dvrx_precompile(dvrx_projection)
add_library(dvrx::projection ALIAS dvrx_projection)
target_link_libraries(dvrx_projection PUBLIC dvrx::core PRIVATE TBB::tbb dvrx_options)
