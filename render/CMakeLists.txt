# render: turns frame snapshots into pixels. No-op render target, PNG I/O and image diffs (no GL
# needed), and the off-screen GL contexts (OSMesa, EGL surfaceless).
find_package(PNG REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
pkg_check_modules(EGL REQUIRED IMPORTED_TARGET egl)
add_library(qs_render STATIC render_target.cpp png.cpp imgdiff.cpp gl_context.cpp)
target_link_libraries(qs_render PUBLIC qs_sim qs_flags PNG::PNG PkgConfig::OSMESA PkgConfig::EGL)
