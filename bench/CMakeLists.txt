# Benchmarks: each bench/<name>_bench.cpp becomes build/bench/dvrx_<name>_bench. They are run
# by hand or by `make bench`, never by ctest (timings are not tests).
file(GLOB DVRX_BENCHES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(src ${DVRX_BENCHES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(dvrx_${name} ${src})
    set_target_properties(dvrx_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
    target_link_libraries(dvrx_${name} PRIVATE dvrx::renderers
                          dvrx::crossval dvrx_options)
    target_compile_definitions(dvrx_${name} PRIVATE DVRX_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
