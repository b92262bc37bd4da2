# dvrx::report — what people look at, made from crossval's typed results: the HTML report,
# sculpted surfaces (VRML97, glTF), contribution isosurfaces as glTF, the pixel-probe plot.
file(GLOB DVRX_REPORT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(dvrx_report STATIC ${DVRX_REPORT_SOURCES})
dvrx_precompile(dvrx_report)
add_library(dvrx::report ALIAS dvrx_report)
target_link_libraries(dvrx_report PUBLIC dvrx::crossval TinyGLTF::TinyGLTF PRIVATE dvrx_options)
