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
