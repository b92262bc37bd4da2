# dvrx::renderers — the one place that names both renderer libraries: the algorithm registry
# with every built algorithm attached. Front ends (apps/, and the tests) take it from here and
# hand it to crossval/, which sees algorithms only through core/algorithm.h.
add_library(dvrx_renderers STATIC renderers.cpp)
add_library(dvrx::renderers ALIAS dvrx_renderers)
target_link_libraries(dvrx_renderers PUBLIC dvrx::raycast dvrx::projection PRIVATE dvrx_options)
