# dvrx::serve — the web workbench (docs/serve.md): an HTTP server (cpp-httplib) with a JSON API
# over the typed library and the static page of serve/web/. apps/ runs it as `dvrx serve`.
file(GLOB DVRX_SERVE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(dvrx_serve STATIC ${DVRX_SERVE_SOURCES})
add_library(dvrx::serve ALIAS dvrx_serve)
target_compile_definitions(dvrx_serve PRIVATE DVRX_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(dvrx_serve PUBLIC dvrx::renderers dvrx::report PkgConfig::HTTPLIB
                      PRIVATE dvrx_options)
