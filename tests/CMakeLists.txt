# One Catch2 binary per part: tests/<part>_<feature>_test.cpp → dvrx_<part>_tests.
# Each binary links only its part and what lies below it (docs/architecture.md), so a test
# cannot reach past the layering either: raycast and projection tests get io/ for scenes;
# renderers/ tests (the ones that need both renderers: reciprocity, footprints against
# ray-exact's walk) and everything above get the registry of built algorithms.
# Tests that read ../shared/data get its path from DVRX_SHARED_DATA (skipped when absent).
set(DVRX_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "Real volumes")
set(DVRX_TEST_LIBS_core dvrx::core)
set(DVRX_TEST_LIBS_io dvrx::io OpenEXR::OpenEXR PkgConfig::GIFLIB) # OpenEXR: io_exr_inspect_test writes its own files; giflib: io_gif_test decodes
set(DVRX_TEST_LIBS_raycast dvrx::raycast dvrx::io)
set(DVRX_TEST_LIBS_projection dvrx::projection dvrx::io)
set(DVRX_TEST_LIBS_renderers dvrx::renderers dvrx::io)
set(DVRX_TEST_LIBS_crossval dvrx::crossval dvrx::renderers)
set(DVRX_TEST_LIBS_report dvrx::report dvrx::renderers)
set(DVRX_TEST_LIBS_bench dvrx::bench dvrx::renderers)
set(DVRX_TEST_LIBS_sweep dvrx::sweep dvrx::renderers)
set(DVRX_TEST_LIBS_apps dvrx::report dvrx::bench dvrx::renderers PkgConfig::GIFLIB) # giflib: the turntable GIFs decoded
set(DVRX_TEST_LIBS_serve dvrx::serve dvrx::renderers)
set(DVRX_TEST_LIBS_mpi dvrx::mpi dvrx::renderers dvrx::io)
set(DVRX_TEST_HELPERS_core test_support.cpp)
set(DVRX_TEST_HELPERS_io test_support.cpp test_scene.cpp)
set(DVRX_TEST_HELPERS_raycast ${DVRX_TEST_HELPERS_io})
set(DVRX_TEST_HELPERS_projection ${DVRX_TEST_HELPERS_io})
set(DVRX_TEST_HELPERS_renderers ${DVRX_TEST_HELPERS_io} test_registry.cpp)
set(DVRX_TEST_HELPERS_crossval ${DVRX_TEST_HELPERS_renderers})
set(DVRX_TEST_HELPERS_report ${DVRX_TEST_HELPERS_renderers})
set(DVRX_TEST_HELPERS_bench ${DVRX_TEST_HELPERS_renderers})
set(DVRX_TEST_HELPERS_sweep ${DVRX_TEST_HELPERS_renderers})
set(DVRX_TEST_HELPERS_apps ${DVRX_TEST_HELPERS_renderers})
set(DVRX_TEST_HELPERS_serve ${DVRX_TEST_HELPERS_renderers})
set(DVRX_TEST_HELPERS_mpi ${DVRX_TEST_HELPERS_renderers})
# These tests compile on their own, outside the unity batches, so that adding them regrouped none
# of the other files of their binaries (two files of one batch cannot share an anonymous-namespace
# name, docs/testing.md).
set_source_files_properties(io_data_path_test.cpp io_output_set_test.cpp apps_interrupt_test.cpp
    apps_demo_report_test.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
foreach(part core io raycast projection renderers crossval report bench sweep apps serve mpi)
    file(GLOB part_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${part}_*_test.cpp)
    if(NOT part_tests)
        continue()
    endif()
    list(TRANSFORM DVRX_TEST_HELPERS_${part} PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/
         OUTPUT_VARIABLE helpers)
    add_executable(dvrx_${part}_tests ${part_tests} ${helpers})
    target_link_libraries(dvrx_${part}_tests PRIVATE ${DVRX_TEST_LIBS_${part}}
                          Catch2::Catch2WithMain dvrx_options dvrx_glue_options)
    target_compile_definitions(dvrx_${part}_tests PRIVATE
        DVRX_SHARED_DATA="${DVRX_SHARED_DATA}"
        DVRX_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
        DVRX_BINARY="$<TARGET_FILE:dvrx>")
    # The tests that run the dvrx command need it built; the TSan build runs none of them and
    # builds only the libraries its suites link (CI time).
    if(NOT DVRX_TSAN)
        add_dependencies(dvrx_${part}_tests dvrx)
    endif()
    if(NOT first_test_target)
        set(first_test_target dvrx_${part}_tests)
        dvrx_precompile(${first_test_target} <catch2/catch.hpp> <cmath> <algorithm>)
    elseif(DVRX_PCH)
        target_precompile_headers(dvrx_${part}_tests REUSE_FROM ${first_test_target})
    endif()
    # Labels: the stress suite's tests ([stress]: `dvrx stress --quick` and its options) carry
    # `stress` (ctest -L stress); the few long whole-dataset sweeps ([heavy]) carry `heavy`, which
    # the sanitizer pass leaves out (they run in the release pass; docs/testing.md). Each test is
    # registered once, so the registration guard below still counts right.
    catch_discover_tests(dvrx_${part}_tests TEST_SPEC "[stress]" TEST_PREFIX "${part}:"
        PROPERTIES ENVIRONMENT "DVRX_SHARED_DATA=${DVRX_SHARED_DATA}" LABELS stress)
    catch_discover_tests(dvrx_${part}_tests TEST_SPEC "[heavy]" TEST_PREFIX "${part}:"
        PROPERTIES ENVIRONMENT "DVRX_SHARED_DATA=${DVRX_SHARED_DATA}" LABELS heavy)
    # [mpi]: the runs under mpirun (tests/mpi_mpirun_test.cpp, compiled only when MPI was
    # found) carry `mpi`, which the ASan pass leaves out (Open MPI's own allocations; Makefile).
    catch_discover_tests(dvrx_${part}_tests TEST_SPEC "[mpi]" TEST_PREFIX "${part}:"
        PROPERTIES ENVIRONMENT "DVRX_SHARED_DATA=${DVRX_SHARED_DATA}" LABELS mpi)
    catch_discover_tests(dvrx_${part}_tests TEST_SPEC "~[stress]~[heavy]~[mpi]" TEST_PREFIX "${part}:"
        PROPERTIES ENVIRONMENT "DVRX_SHARED_DATA=${DVRX_SHARED_DATA}")
endforeach()

# Guard: every Catch2 test case above is registered with ctest (scripts/check-test-registration.sh).
add_test(NAME meta:every-catch-test-is-registered
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-test-registration.sh ${CMAKE_BINARY_DIR})

# Layering (docs/architecture.md): every #include and link line follows the part graph, and the
# check itself fails on planted bad includes.
add_test(NAME meta:layering COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-layering.sh ${PROJECT_SOURCE_DIR})
add_test(NAME meta:layering-catches-bad-includes
         COMMAND ${PROJECT_SOURCE_DIR}/tests/layering_test.sh ${PROJECT_SOURCE_DIR})

# make data (scripts/fetch-data.py), offline: the manifest against ../shared/data, a local mirror,
# downloads from a loopback HTTP server (corrupted and missing files too). The short form, a few
# seconds; `tests/fetch_data_test.py --shared DIR --full` covers every dataset.
find_program(DVRX_PYTHON3 python3)
if(DVRX_PYTHON3)
    add_test(NAME meta:fetch-data
             COMMAND ${DVRX_PYTHON3} ${PROJECT_SOURCE_DIR}/tests/fetch_data_test.py
                     --shared ${DVRX_SHARED_DATA})
endif()
