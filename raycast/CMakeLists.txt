# dvrx::raycast — image-order algorithms (ray-*). Depends on core only.
file(GLOB DVRX_RAYCAST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(dvrx_raycast STATIC ${DVRX_RAYCAST_SOURCES})
dvrx_precompile(dvrx_raycast)
# The dense ray-regular loops compile alone (sample_packets.cpp also keeps its AVX2 functions
# out of other units): in the unity unit it took the inlining budget of
# the one-at-a-time loop's helpers (docs/raycast.md, "The unit's inlining budget").
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/sample_pairs.cpp
                            ${CMAKE_CURRENT_SOURCE_DIR}/sample_packets.cpp
                            ${CMAKE_CURRENT_SOURCE_DIR}/face_packets.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
# Their AVX-512 targets include FMA: no fused multiply-adds there, so that each lane keeps the bits
# of the one-ray loop (docs/raycast.md, "Ray packets"). Without the precompiled header, whose
# options GCC would restore over -ffp-contract=off.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/sample_packets.cpp
                            ${CMAKE_CURRENT_SOURCE_DIR}/face_packets.cpp
                            PROPERTIES COMPILE_OPTIONS "-ffp-contract=off"
                                       SKIP_PRECOMPILE_HEADERS ON)
add_library(dvrx::raycast ALIAS dvrx_raycast)
target_link_libraries(dvrx_raycast PUBLIC dvrx::core PRIVATE embree TBB::tbb dvrx_options)
