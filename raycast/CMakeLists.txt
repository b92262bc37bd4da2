# dvrx::raycast — image-order algorithms (ray-*). Depends on core only.
file(GLOB DVRX_RAYCAST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(dvrx_raycast STATIC ${DVRX_RAYCAST_SOURCES})
dvrx_precompile(dvrx_raycast)
# The dense ray-regular loop compiles alone: in the unity unit it took the inlining budget of
# the one-at-a-time loop's helpers (docs/raycast.md, "The unit's inlining budget").
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/sample_pairs.cpp
                            PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
add_library(dvrx::raycast ALIAS dvrx_raycast)
target_link_libraries(dvrx_raycast PUBLIC dvrx::core PRIVATE embree TBB::tbb dvrx_options)
