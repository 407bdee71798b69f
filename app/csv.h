#pragma once
// One line of the CSV summaries quicksand writes (sweep.csv, trade.csv) split into its fields:
// comma-separated, a field in double quotes may hold commas, and "" inside quotes is one quote
// (RFC 4180, one line; the summaries never hold a newline in a field). Shared by the readers of
// `figures` and `trade`.

#include <string>
#include <vector>

namespace qs {

inline std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"')
        cur += '"', ++i;
      else if (c == '"')
        quoted = false;
      else
        cur += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.push_back(cur), cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

}  // namespace qs
