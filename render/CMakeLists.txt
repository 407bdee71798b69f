# render: turns frame snapshots into pixels. This issue provides the target and its no-op
# render target; the OSMesa/EGL renderer arrives with the renderer issue.
add_library(qs_render STATIC render_target.cpp)
target_link_libraries(qs_render PUBLIC qs_sim qs_flags)
