# dvrx::io — everything that touches a file format: volume formats and generators, scene
# parsing, EXR reading and writing, PNG previews, colour maps, fonts, SHA-256, reproduction
# attributes. Above core/; the renderers never link it (docs/architecture.md).
file(GLOB DVRX_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(dvrx_io STATIC ${DVRX_IO_SOURCES})
dvrx_precompile(dvrx_io)
add_library(dvrx::io ALIAS dvrx_io)
target_link_libraries(dvrx_io
    PUBLIC dvrx::core nlohmann_json::nlohmann_json
    PRIVATE OpenEXR::OpenEXR Imath::Imath PkgConfig::STB PkgConfig::GIFLIB ZLIB::ZLIB dvrx_nifti dvrx_teem dvrx_options)
# The project's own data folder, the last place a scene's relative volume.file is looked for
# (SPEC §9, io/data_path.h; `make data` fills it). An installed dvrx is configured with the folder
# it ships its data in, e.g. -DDVRX_DATA_DIR=/usr/local/share/dvrx/data. Set on the one file that
# reads it (which keeps it out of the unity batches), so changing it rebuilds nothing else.
set(DVRX_DATA_DIR "${PROJECT_SOURCE_DIR}/data" CACHE PATH "The project's data folder (make data)")
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/data_path.cpp PROPERTIES
    COMPILE_DEFINITIONS "DVRX_DATA_DIR=\"${DVRX_DATA_DIR}\"")
