#pragma once
// `quicksand trade`'s table (app/trade_table.cpp): what trade_cmd.cpp, which runs the variants,
// needs from the table's side. trade_rows and trade_markdown, the tested pure functions, are
// declared with the study's types in app/trade_cmd.h.

#include <filesystem>
#include <string>
#include <vector>

#include "app/trade_cmd.h"
#include "render/plot.h"

namespace qs {

/// The name of the study's reference variant (the accurate numerics).
inline constexpr const char* kTradeReference = "reference";

/// v with `digits` significant digits ("%.*g"): the numbers of the table, the CSV and the sweep files.
std::string trade_g(double v, int digits = 4);

/// Variant v's cases as its sweep wrote them in dir/sweep.csv (none when it has none yet);
/// particles: the bed count + 1 of the variant's scene. StateFileError for a missing column or a
/// short row.
std::vector<TradeCase> read_trade_cases(const std::filesystem::path& dir, const TradeVariant& v, double particles);

/// The table as CSV (trade.csv): a header line, then one line per row.
std::string trade_csv(const std::vector<TradeRow>& rows);

/// The Pareto plot (pareto.png): per lever one point per variant, x = the median particle-step
/// cost, y = the worst |Z_max error| (%), with a bar of +-1 standard error at that case, and the
/// reference's largest single-run scatter across the plot. A variant at fewer cases (narrowed) is
/// its lever's second series, its label naming the cases; one with fewer finished runs than it
/// plans is drawn hollow, its label saying how many of them it has. Each point is labelled with
/// its setting (the variant's label: "0.5", "balanced").
std::vector<Axes> pareto_panels(const std::vector<TradeVariant>& variants, const std::vector<TradeRow>& rows);

}  // namespace qs
