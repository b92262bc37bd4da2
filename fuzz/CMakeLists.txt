# libFuzzer targets, one per parser (docs/testing.md). Configured only with DVRX_FUZZ=ON and
# clang (the "fuzz" preset); `make fuzz` builds and runs them.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "DVRX_FUZZ needs clang and libFuzzer: use `cmake --preset fuzz`")
endif()

# Every dvrx target links dvrx_sanitizers, so this instruments the parsers in dvrx::core for
# libFuzzer's coverage feedback and checks them with ASan + UBSan (interface properties are
# read when the build is generated, so adding them here reaches targets defined earlier).
target_compile_options(dvrx_sanitizers INTERFACE -fsanitize=fuzzer-no-link,address,undefined
                       -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
target_link_options(dvrx_sanitizers INTERFACE -fsanitize=address,undefined)

set(DVRX_FUZZ_TARGETS scene tf raw nrrd metaimage nifti vtk outside)
add_library(dvrx_fuzz_support STATIC fuzz_support.cpp)
target_link_libraries(dvrx_fuzz_support PUBLIC dvrx::io)
foreach(t ${DVRX_FUZZ_TARGETS})
    add_executable(${t}_fuzz ${t}_fuzz.cpp)
    target_link_libraries(${t}_fuzz PRIVATE dvrx_fuzz_support)
    target_link_options(${t}_fuzz PRIVATE -fsanitize=fuzzer)
    set_target_properties(${t}_fuzz PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endforeach()

# Seed corpora are generated, not stored: scenes/ as they are, and small files in every header
# format made from the ../shared/data sidecars (see make_corpus.cpp). A plain program: no
# fuzzer or sanitizer flags.
add_executable(dvrx_fuzz_corpus make_corpus.cpp)
target_link_libraries(dvrx_fuzz_corpus PRIVATE nlohmann_json::nlohmann_json ZLIB::ZLIB)
set_target_properties(dvrx_fuzz_corpus PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                      ${CMAKE_CURRENT_BINARY_DIR})

list(TRANSFORM DVRX_FUZZ_TARGETS APPEND _fuzz OUTPUT_VARIABLE fuzz_executables)
add_custom_target(fuzz_targets DEPENDS ${fuzz_executables} dvrx_fuzz_corpus)
