# render: turns frame snapshots into pixels. No-op render target, PNG I/O and image diffs (no GL
# needed), and the off-screen GL contexts (OSMesa, EGL surfaceless).
find_package(PNG REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
pkg_check_modules(EGL REQUIRED IMPORTED_TARGET egl)
find_library(STB_LIBRARY stb REQUIRED)
find_path(STB_INCLUDE stb/stb_truetype.h REQUIRED)
add_library(qs_render STATIC render_target.cpp png.cpp imgdiff.cpp gl_context.cpp colormap.cpp font.cpp frame_renderer.cpp plot.cpp)
target_include_directories(qs_render SYSTEM PUBLIC ${STB_INCLUDE})
target_compile_definitions(qs_render PUBLIC QS_ASSETS_DIR="${CMAKE_SOURCE_DIR}/assets")
target_link_libraries(qs_render PUBLIC qs_sim qs_flags PNG::PNG ${STB_LIBRARY} ${CMAKE_DL_LIBS})
# OSMesa and EGL are loaded at run time (dlopen): only their headers are needed here
target_include_directories(qs_render SYSTEM PRIVATE ${OSMESA_INCLUDE_DIRS} ${EGL_INCLUDE_DIRS})
