# INTERFACE targets carrying warnings and sanitizer flags; every dvrx target links them.
add_library(dvrx_warnings INTERFACE)
target_compile_options(dvrx_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                       -Wno-restrict # GCC 12 false positives inside std::string
                       $<$<BOOL:${DVRX_WERROR}>:-Werror>)

add_library(dvrx_sanitizers INTERFACE)
if(DVRX_SANITIZE)
    target_compile_options(dvrx_sanitizers INTERFACE -fsanitize=address,undefined
                           -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
    target_link_options(dvrx_sanitizers INTERFACE -fsanitize=address,undefined)
endif()
if(DVRX_TSAN)
    target_compile_options(dvrx_sanitizers INTERFACE -fsanitize=thread -fno-omit-frame-pointer)
    target_link_options(dvrx_sanitizers INTERFACE -fsanitize=thread)
endif()

add_library(dvrx_options INTERFACE)
target_link_libraries(dvrx_options INTERFACE dvrx_warnings dvrx_sanitizers)

# Precompiled headers for the heavy third-party headers (nlohmann/json, glm, CLI11, Catch2):
# they are most of the compile time of a clean build, which CI pays on 2 cores.
option(DVRX_PCH "Precompile the heavy third-party headers" ON)
set(DVRX_PCH_COMMON <vector> <string> <map> <optional> <functional> <filesystem> <cstdint>
    <glm/glm.hpp> <nlohmann/json.hpp>)
function(dvrx_precompile target)
    if(DVRX_PCH)
        target_precompile_headers(${target} PRIVATE ${DVRX_PCH_COMMON} ${ARGN})
    endif()
endfunction()

# The command-line glue (apps/) and the test drivers hold no hot loops; at -O1 they compile in
# about half the time of -O3 while the libraries they call stay at the build type's level.
add_library(dvrx_glue_options INTERFACE)
target_compile_options(dvrx_glue_options INTERFACE $<$<CONFIG:Release,RelWithDebInfo>:-O1>)
