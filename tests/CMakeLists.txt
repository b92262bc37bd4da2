# One Catch2 binary per part: tests/<part>_<feature>_test.cpp → dvrx_<part>_tests.
# Tests that read ../shared/data get its path from DVRX_SHARED_DATA (skipped when absent).
set(DVRX_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "Real volumes")
foreach(part core raycast projection crossval apps)
    file(GLOB part_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${part}_*_test.cpp)
    if(NOT part_tests)
        continue()
    endif()
    add_executable(dvrx_${part}_tests ${part_tests} ${CMAKE_CURRENT_SOURCE_DIR}/test_support.cpp)
    target_link_libraries(dvrx_${part}_tests PRIVATE dvrx::core dvrx::raycast dvrx::projection
                          dvrx::crossval Catch2::Catch2WithMain dvrx_options dvrx_glue_options)
    target_compile_definitions(dvrx_${part}_tests PRIVATE
        DVRX_SHARED_DATA="${DVRX_SHARED_DATA}"
        DVRX_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
        DVRX_BINARY="$<TARGET_FILE:dvrx>")
    add_dependencies(dvrx_${part}_tests dvrx)
    if(NOT first_test_target)
        set(first_test_target dvrx_${part}_tests)
        dvrx_precompile(${first_test_target} <catch2/catch.hpp> <cmath> <algorithm>)
    elseif(DVRX_PCH)
        target_precompile_headers(dvrx_${part}_tests REUSE_FROM ${first_test_target})
    endif()
    if(part STREQUAL "apps")
        # The stress suite's tests ([stress]: `dvrx stress --quick` and its options) carry the
        # ctest label `stress` (ctest -L stress); every other apps test is discovered as usual.
        # Each test is registered once, so the registration guard below still counts right.
        catch_discover_tests(dvrx_${part}_tests TEST_SPEC "[stress]" TEST_PREFIX "${part}:"
            PROPERTIES ENVIRONMENT "DVRX_SHARED_DATA=${DVRX_SHARED_DATA}" LABELS stress)
        catch_discover_tests(dvrx_${part}_tests TEST_SPEC "~[stress]" TEST_PREFIX "${part}:"
            PROPERTIES ENVIRONMENT "DVRX_SHARED_DATA=${DVRX_SHARED_DATA}")
    else()
        catch_discover_tests(dvrx_${part}_tests TEST_PREFIX "${part}:"
            PROPERTIES ENVIRONMENT "DVRX_SHARED_DATA=${DVRX_SHARED_DATA}")
    endif()
endforeach()

# Guard: every Catch2 test case above is registered with ctest (scripts/check-test-registration.sh).
add_test(NAME meta:every-catch-test-is-registered
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-test-registration.sh ${CMAKE_BINARY_DIR})
