# dvrx::sweep — sweeps of many comparisons (docs/sweep.md): the sweep file expanded into items,
# each run through crossval::compare, the per-item folders and the sweep's table and plot.
file(GLOB DVRX_SWEEP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(dvrx_sweep STATIC ${DVRX_SWEEP_SOURCES})
dvrx_precompile(dvrx_sweep)
add_library(dvrx::sweep ALIAS dvrx_sweep)
target_link_libraries(dvrx_sweep PUBLIC dvrx::report PRIVATE dvrx_options)
