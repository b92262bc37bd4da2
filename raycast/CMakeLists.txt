# dvrx::raycast — image-order algorithms (ray-*). Depends on core only.
file(GLOB DVRX_RAYCAST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(dvrx_raycast STATIC ${DVRX_RAYCAST_SOURCES})
dvrx_precompile(dvrx_raycast)
add_library(dvrx::raycast ALIAS dvrx_raycast)
target_link_libraries(dvrx_raycast PUBLIC dvrx::core PRIVATE embree TBB::tbb dvrx_options)
