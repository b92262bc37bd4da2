# The Python module `dvrx` (docs/python.md): a package folder <build>/python/dvrx/ holding the
# compiled extension _dvrx, __init__.py, the type stubs and py.typed, so that
#   PYTHONPATH=<build>/python python3 -c 'import dvrx'
# works from the build tree; `cmake --install <build>` puts the same package into Python's
# site-packages (DVRX_PYTHON_INSTALL_DIR). Built only when pybind11 and Python's headers are
# there, and never in the sanitizer and fuzz builds (a Python extension cannot carry their
# runtimes), which skip it quietly.
if(DVRX_SANITIZE OR DVRX_TSAN OR DVRX_FUZZ)
    return()
endif()

# The system's Python unless one is given (-DPython_EXECUTABLE=... or -DPYTHON_EXECUTABLE=...).
if(NOT Python_EXECUTABLE AND PYTHON_EXECUTABLE)
    set(Python_EXECUTABLE "${PYTHON_EXECUTABLE}")
endif()
if(NOT Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3)
endif()
set(PYTHON_EXECUTABLE "${Python_EXECUTABLE}")
find_package(Python 3.8 COMPONENTS Interpreter Development.Module QUIET)
if(NOT Python_Development.Module_FOUND)
    message(STATUS "dvrx: Python module not built (no Python headers: install python3-dev)")
    return()
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 CONFIG QUIET)
if(NOT pybind11_FOUND)
    message(STATUS "dvrx: Python module not built (pybind11 not found: install pybind11-dev)")
    return()
endif()
message(STATUS "dvrx: Python module for ${Python_EXECUTABLE} (${Python_VERSION}), "
               "pybind11 ${pybind11_VERSION}")

# No link-time optimisation (pybind11's default in Release): the libraries it links are not
# built for it, and an LTO link of the whole module costs minutes on 2 cores.
set(CMAKE_INTERPROCEDURAL_OPTIMIZATION OFF)

set(DVRX_PYTHON_PACKAGE_DIR ${CMAKE_BINARY_DIR}/python/dvrx)
pybind11_add_module(dvrx_python MODULE module.cpp py_common.cpp py_scene.cpp py_render.cpp
                    py_compare.cpp py_image_metrics.cpp py_judge.cpp)
set_target_properties(dvrx_python PROPERTIES OUTPUT_NAME _dvrx
                      LIBRARY_OUTPUT_DIRECTORY ${DVRX_PYTHON_PACKAGE_DIR}
                      # pybind11 headers are heavy: one object per file, not a unity build
                      UNITY_BUILD OFF)
# python/ is a front end: core, io, renderers, crossval, report (scripts/check-layering.sh).
target_link_libraries(dvrx_python PRIVATE dvrx::core dvrx::io dvrx::renderers dvrx::crossval
                      dvrx::report dvrx_options)

# The pure-Python files, copied next to the extension whenever they change.
set(DVRX_PYTHON_FILES dvrx/__init__.py dvrx/__init__.pyi dvrx/_dvrx.pyi dvrx/py.typed)
set(copied)
foreach(f IN LISTS DVRX_PYTHON_FILES)
    set(out ${CMAKE_BINARY_DIR}/python/${f})
    add_custom_command(OUTPUT ${out}
                       COMMAND ${CMAKE_COMMAND} -E copy_if_different
                               ${CMAKE_CURRENT_SOURCE_DIR}/${f} ${out}
                       DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${f}
                       COMMENT "python/${f}" VERBATIM)
    list(APPEND copied ${out})
endforeach()
add_custom_target(dvrx_python_files ALL DEPENDS ${copied})
add_dependencies(dvrx_python dvrx_python_files)

# cmake --install: the package into Python's site-packages for compiled modules (sysconfig's
# platlib: /usr/local/lib/python3.X/dist-packages on Debian, on sys.path of /usr/bin/python3),
# kept relative to the install prefix when it lies under it, so that --prefix DIR stages it
# under DIR; or elsewhere with -DDVRX_PYTHON_INSTALL_DIR=... (a virtual environment's
# site-packages).
execute_process(COMMAND ${Python_EXECUTABLE} -c "import sysconfig; print(sysconfig.get_path('platlib'))"
                OUTPUT_VARIABLE dvrx_platlib OUTPUT_STRIP_TRAILING_WHITESPACE)
if(dvrx_platlib MATCHES "^${CMAKE_INSTALL_PREFIX}/")
    file(RELATIVE_PATH dvrx_platlib ${CMAKE_INSTALL_PREFIX} ${dvrx_platlib})
endif()
set(DVRX_PYTHON_INSTALL_DIR "${dvrx_platlib}" CACHE PATH
    "Where cmake --install puts the Python package dvrx (relative: under the install prefix)")
install(TARGETS dvrx_python LIBRARY DESTINATION ${DVRX_PYTHON_INSTALL_DIR}/dvrx
        COMPONENT python)
foreach(f IN LISTS DVRX_PYTHON_FILES)
    install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/${f} DESTINATION ${DVRX_PYTHON_INSTALL_DIR}/dvrx
            COMPONENT python)
endforeach()
