# The dvrx command: parses arguments and calls the libraries.
file(GLOB DVRX_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(dvrx ${DVRX_APP_SOURCES})
target_link_libraries(dvrx PRIVATE dvrx::renderers dvrx::report dvrx::bench dvrx::sweep dvrx::serve
                      dvrx::mpi
                      CLI11::CLI11 dvrx_options dvrx_glue_options)
dvrx_precompile(dvrx <CLI/CLI.hpp> <regex> <iostream>)
