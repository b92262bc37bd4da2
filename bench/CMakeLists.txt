# dvrx::bench — the benchmark library: timed runs of an algorithm (warm-up, interleaved thread
# counts, medians), errors against ray-exact, convergence series and fits, Pareto fronts, CSV and
# JSON rows, SVG plots. `dvrx bench` and the programs below use it.
add_library(dvrx_bench STATIC bench.cpp suite.cpp)
dvrx_precompile(dvrx_bench)
add_library(dvrx::bench ALIAS dvrx_bench)
target_link_libraries(dvrx_bench PUBLIC dvrx::report PRIVATE dvrx_options) # report: the SVG plots

# Benchmark programs: each bench/<name>_bench.cpp becomes build/bench/dvrx_<name>_bench. They are
# run by hand or by `make bench`, never by ctest (timings are not tests). They time the release
# build only; sanitizer builds skip them (CI time).
if(NOT DVRX_SANITIZE AND NOT DVRX_TSAN AND NOT DVRX_FUZZ)
    file(GLOB DVRX_BENCHES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
    foreach(src ${DVRX_BENCHES})
        get_filename_component(name ${src} NAME_WE)
        add_executable(dvrx_${name} ${src})
        set_target_properties(dvrx_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                              ${CMAKE_BINARY_DIR}/bench)
        target_link_libraries(dvrx_${name} PRIVATE dvrx::renderers dvrx::bench dvrx_options)
        target_compile_definitions(dvrx_${name} PRIVATE DVRX_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    endforeach()
    # The MPI scaling driver renders the regions of mpi/decomposition.h alone (make bench-mpi).
    target_link_libraries(dvrx_mpi_scaling_bench PRIVATE dvrx::mpi dvrx::io)
    # The one bench with a ctest smoke form: tiny sizes, checks that it runs and writes its files
    # (no timing is judged). The full run is `make bench-scaling`.
    add_test(NAME smoke:bench-scaling
             COMMAND dvrx_scaling_bench --quick -o ${CMAKE_BINARY_DIR}/bench/scaling-smoke)
endif()
