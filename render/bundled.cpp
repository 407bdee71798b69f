#include "render/bundled.h"

#include <cstdlib>
#include <filesystem>
#include <system_error>

namespace qs {

std::string bundled_dir() {
  namespace fs = std::filesystem;
  if (const char* d = std::getenv("QUICKSAND_DATA_DIR"); d && *d) return d;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path installed = exe.parent_path().parent_path() / "share" / "quicksand";
    if (fs::is_directory(installed / "assets", ec)) return installed.string();
  }
  return QS_BUNDLED_SOURCE_DIR;  // the source tree (a build that is not installed)
}

std::string bundled_path(const std::string& relative) {
  return (std::filesystem::path(bundled_dir()) / relative).string();
}

}  // namespace qs
