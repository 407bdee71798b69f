// A build without GL (-DQS_WITH_GL=OFF): compiled instead of render_sink.cpp and plot_cmd.cpp.
// Everything that would draw a picture throws the no-GL GlError (render/gl_build.h; exit code 2 on
// the command line). cmd_run and cmd_render refuse earlier, before anything is run or written;
// these stand-ins keep the rest of app/ free of #if.

#include "app/plot_cmd.h"
#include "app/render_sink.h"
#include "render/gl_build.h"

#if QS_WITH_GL
#error "app/no_gl.cpp is for builds with -DQS_WITH_GL=OFF only"
#endif

namespace qs {

RenderSink::RenderSink(const RenderOptions&, const std::string&, double, double, const std::string& outdir,
                       std::int64_t first_index, std::vector<double>, std::size_t capacity)
    : outdir_(outdir), capacity_(capacity), next_index_(first_index) {
  no_gl();
}

RenderSink::~RenderSink() = default;

void RenderSink::frame(const Frame&) { no_gl(); }

void RenderSink::close() {}

int cmd_plot(const PlotCmdOptions&) {
  no_gl("`quicksand plot` draws a picture; rebuild with GL (-DQS_WITH_GL=ON, the default)");
}

int cmd_plot(const std::vector<std::string>&, const std::string&, const std::string&, int, int) {
  no_gl("`quicksand plot` draws a picture; rebuild with GL (-DQS_WITH_GL=ON, the default)");
}

void write_plot_png(const std::vector<Axes>&, const std::string&, const std::string&, int, int, const std::string&) {
  no_gl("a plot is a picture; rebuild with GL (-DQS_WITH_GL=ON, the default)");
}

}  // namespace qs
