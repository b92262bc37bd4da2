# dvrx::core — the shared contracts: grid, TF, camera, segments, metrics, layered image and I/O.
file(GLOB DVRX_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(dvrx_core STATIC ${DVRX_CORE_SOURCES})
dvrx_precompile(dvrx_core)
add_library(dvrx::core ALIAS dvrx_core)
target_include_directories(dvrx_core PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(dvrx_core PUBLIC DVRX_VERSION="${PROJECT_VERSION}")
target_link_libraries(dvrx_core
    PUBLIC glm::glm nlohmann_json::nlohmann_json TBB::tbb dvrx_options
    PRIVATE OpenEXR::OpenEXR Imath::Imath PkgConfig::STB ZLIB::ZLIB dvrx_nifti dvrx_teem)
