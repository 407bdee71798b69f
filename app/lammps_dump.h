#pragma once
// LAMMPS text dumps (dump custom / dump local), as the decks of `export-scene` write them, for
// `import-lammps` (app/lammps_engine.h).
//
// Design note: one reader for both kinds: blocks of ITEM: [TIME,] TIMESTEP, NUMBER OF ATOMS /
// ENTRIES, [BOX BOUNDS,] ATOMS / ENTRIES <columns> and that many rows. Every number is checked
// (the step an integer >= 0, counts within 0 .. 100,000,000, the time and every value finite, each
// row as wide as the column list); any refusal is a ParameterError "FILE:LINE: what is wrong".

#include <cstdint>
#include <string>
#include <vector>

namespace qs {

struct DumpBlock {
  std::int64_t step = 0;
  double time = -1;  // s, from ITEM: TIME; -1 when the dump has none
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
};

/// The blocks of the dump at `path`.
std::vector<DumpBlock> read_dump(const std::string& path);
/// The same on the dump's text (`path` names it in messages).
std::vector<DumpBlock> parse_dump(const std::string& text, const std::string& path);
/// The index of column `name` in `b`; ParameterError naming `file` if there is none.
std::size_t dump_column(const DumpBlock& b, const std::string& name, const std::string& file);

}  // namespace qs
