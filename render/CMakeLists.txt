# render: turns frame snapshots into pixels. In every build: the no-op render target, PNG I/O,
# image diffs and the render options (no GL needed). With QS_WITH_GL (the default): the off-screen GL
# contexts (OSMesa, EGL surfaceless), the frame renderer, the plots and their font and colour maps.
if(QS_WITH_GL)
  # The GL headers the renderer includes. The libraries themselves are not linked: OSMesa and EGL
  # are loaded at run time (dlopen), so only the headers are needed here.
  find_package(PkgConfig QUIET)
  if(PKG_CONFIG_FOUND)
    pkg_check_modules(OSMESA QUIET osmesa)
    pkg_check_modules(EGL QUIET egl)
  endif()
  set(QS_GL_INCLUDE_DIRS "")
  set(QS_GL_MISSING "")
  foreach(header_package GL/gl.h:libgl-dev GL/glext.h:libgl-dev GL/osmesa.h:libosmesa6-dev EGL/egl.h:libegl-dev
                         EGL/eglext.h:libegl-dev KHR/khrplatform.h:libgl-dev)
    string(REPLACE ":" ";" hp ${header_package})
    list(GET hp 0 header)
    list(GET hp 1 package)
    string(MAKE_C_IDENTIFIER "QS_HEADER_${header}" var)
    find_path(${var} ${header} HINTS ${OSMESA_INCLUDE_DIRS} ${EGL_INCLUDE_DIRS})
    if(${var})
      list(APPEND QS_GL_INCLUDE_DIRS ${${var}})
    else()
      list(APPEND QS_GL_MISSING "${header} (${package})")
    endif()
  endforeach()
  if(QS_GL_MISSING)
    list(JOIN QS_GL_MISSING ", " missing)
    message(FATAL_ERROR
      "QS_WITH_GL=ON (the default) builds the pictures and needs the OpenGL headers, but these were not found: "
      "${missing}. Install them (./setup.sh does; or apt-get install libosmesa6-dev libegl-dev), or configure "
      "with -DQS_WITH_GL=OFF for a build without pictures (run with render.enabled = false, info, export, bed, "
      "bench, imgdiff and keys work; render and plot refuse).")
  endif()
  list(REMOVE_DUPLICATES QS_GL_INCLUDE_DIRS)
  find_library(STB_LIBRARY stb REQUIRED)
  find_path(STB_INCLUDE stb/stb_truetype.h REQUIRED)
endif()

find_package(PNG REQUIRED)
add_library(qs_render STATIC png.cpp imgdiff.cpp render_options.cpp bundled.cpp)
# bundled files (render/bundled.h): the source tree is the fallback of a binary that is not installed
set_source_files_properties(bundled.cpp PROPERTIES COMPILE_DEFINITIONS QS_BUNDLED_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_link_libraries(qs_render PUBLIC qs_sim qs_flags PNG::PNG)
# QS_WITH_GL=1/0 for every target that links qs_render (app/, tests/): see render/gl_build.h
target_compile_definitions(qs_render PUBLIC QS_WITH_GL=$<BOOL:${QS_WITH_GL}>)
if(QS_WITH_GL)
  target_sources(qs_render PRIVATE gl_context.cpp gl_loader.cpp gl_osmesa.cpp gl_egl.cpp gl_draw.cpp colormap.cpp font.cpp frame_scene.cpp frame_overlays.cpp frame_renderer.cpp plot.cpp vector_out.cpp)
  target_include_directories(qs_render SYSTEM PUBLIC ${STB_INCLUDE} ${QS_GL_INCLUDE_DIRS})
  target_link_libraries(qs_render PUBLIC ${STB_LIBRARY} ${CMAKE_DL_LIBS})
endif()
