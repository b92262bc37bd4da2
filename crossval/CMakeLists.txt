# dvrx::crossval — comparisons. Sees algorithms only through core/algorithm.h.
file(GLOB DVRX_CROSSVAL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(dvrx_crossval STATIC ${DVRX_CROSSVAL_SOURCES})
dvrx_precompile(dvrx_crossval)
add_library(dvrx::crossval ALIAS dvrx_crossval)
target_link_libraries(dvrx_crossval PUBLIC dvrx::io PRIVATE dvrx_options)
