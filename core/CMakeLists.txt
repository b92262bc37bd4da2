# dvrx::core — the shared basis: grid, TF, camera, segments, segment models, metrics, cell
# counting, regular samples, the render harness. Links GLM and TBB only (docs/architecture.md).
file(GLOB DVRX_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(dvrx_core STATIC ${DVRX_CORE_SOURCES})
dvrx_precompile(dvrx_core)
add_library(dvrx::core ALIAS dvrx_core)
target_include_directories(dvrx_core PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(dvrx_core PUBLIC DVRX_VERSION="${PROJECT_VERSION}")
target_link_libraries(dvrx_core PUBLIC glm::glm TBB::tbb dvrx_options)
# The vector lanes of DataSegmentBatch (lanes.cpp): their AVX-512 target includes FMA,
# and no lane may fuse what the scalar code rounds twice (the same bits as integrateDataSegment).
# Alone and without the precompiled header, whose options GCC would restore over
# -ffp-contract=off.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/lanes.cpp
                            PROPERTIES COMPILE_OPTIONS "-ffp-contract=off"
                                       SKIP_PRECOMPILE_HEADERS ON SKIP_UNITY_BUILD_INCLUSION ON)
