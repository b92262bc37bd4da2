# dvrx::io — everything that touches a file format: volume formats and generators, scene
# parsing, EXR reading and writing, PNG previews, colour maps, fonts, SHA-256, reproduction
# attributes. Above core/; the renderers never link it (docs/architecture.md).
file(GLOB DVRX_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(dvrx_io STATIC ${DVRX_IO_SOURCES})
dvrx_precompile(dvrx_io)
add_library(dvrx::io ALIAS dvrx_io)
target_link_libraries(dvrx_io
    PUBLIC dvrx::core nlohmann_json::nlohmann_json
    PRIVATE OpenEXR::OpenEXR Imath::Imath PkgConfig::STB ZLIB::ZLIB dvrx_nifti dvrx_teem dvrx_options)
