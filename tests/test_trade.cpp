// Presets (app/preset.h) and `quicksand trade` (app/trade_cmd.h): what a preset sets, that explicit
// keys win in any order, that "accurate" is the reference, and the quick study end to end on the
// tiny bed (its cost ratios are those the step rules imply).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "app/preset.h"
#include "app/scene.h"
#include "app/trade_cmd.h"
#include "app/trade_table.h"
#include "sim/core.h"

namespace qs {
namespace {

namespace fs = std::filesystem;

TEST(Preset, SetsItsValuesAndExplicitKeysWinInAnyOrder) {
  Scene s = quick_scene();
  apply_setting(s, "preset=fast");
  EXPECT_EQ(s.preset, "fast");
  EXPECT_EQ(s.numerics_stiffness_scale, 0.01);
  EXPECT_EQ(s.numerics_dt_fraction, 0.0) << "fast keeps the 0.2 t_R step (0.5 t_R made the intruder creep)";
  EXPECT_FALSE(s.numerics_frozen_far_field);
  apply_setting(s, "preset=balanced");  // another preset replaces the first one's values
  EXPECT_EQ(s.numerics_stiffness_scale, 0.03);
  apply_setting(s, "numerics.stiffness_scale=0.5");  // after the preset
  EXPECT_EQ(s.numerics_stiffness_scale, 0.5);
  apply_setting(s, "preset=fast");  // an explicit key stays
  EXPECT_EQ(s.numerics_stiffness_scale, 0.5);
  // in a file, before the preset
  const Scene f = parse_scene("numerics.stiffness_scale = 0.2\npreset = \"fast\"\n", "t.toml");
  EXPECT_EQ(f.numerics_stiffness_scale, 0.2);
  const Scene f2 = parse_scene("preset = \"fast\"\n", "t.toml");
  EXPECT_EQ(f2.numerics_stiffness_scale, 0.01);
  EXPECT_FALSE(f2.explicitly_set.count("numerics.stiffness_scale")) << "a preset's value is not explicit";
  try {
    apply_setting(s, "preset=quick");
    FAIL() << "an unknown preset was accepted";
  } catch (const ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("'preset'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("fast, balanced, accurate"), std::string::npos) << e.what();
  }
}

TEST(Preset, ASofteningThatTheBedsOwnWeightWouldCrushIsRefusedUpFrontWithTheStiffnessAllowed) {
  // the 8k bed (8000 grains, 0.24 m: 0.82 m deep) at psi = 1 (rho_p = 4900): a floor grain carries
  // F = 8000 m g / 0.24 m x d_p = 0.524 N; at E x 0.01 two grains overlap by 2.99 % of a radius
  // (Hertz), so E x 0.01 is refused and E x (2.99 / 2)^1.5 = 0.0183 is the least allowed
  Scene s = quick_scene();
  apply_setting(s, "bed.count=8000");
  apply_setting(s, "bed.width=0.24");
  apply_setting(s, "intruder.psi=1");
  apply_setting(s, "preset=fast");
  try {
    validate_scene(s, "t.toml");
    FAIL() << "E x 0.01 at psi = 1 on the 8k bed was accepted";
  } catch (const ParameterError& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("key 'numerics.stiffness_scale' = 0.01 is too soft for this bed"), std::string::npos) << w;
    EXPECT_NE(w.find("0.524 N"), std::string::npos) << w;
    EXPECT_NE(w.find("3 % of a radius"), std::string::npos) << w;
    EXPECT_NE(w.find(">= 0.0183"), std::string::npos) << w;
  }
  apply_setting(s, "preset=balanced");  // E x 0.03: 1.44 %
  EXPECT_NO_THROW(validate_scene(s, "t.toml"));
  apply_setting(s, "preset=fast");
  apply_setting(s, "intruder.psi=3");  // rho_p / 3: 1.44 %
  EXPECT_NO_THROW(validate_scene(s, "t.toml"));
  EXPECT_NO_THROW(validate_scene(quick_scene(), "t.toml"));  // the real stiffness is never refused
}

TEST(Preset, AccurateIsTheReferenceAndTheParametersSayWhatAPresetUsed) {
  const Scene ref = quick_scene();
  Scene acc = quick_scene();
  apply_setting(acc, "preset=accurate");
  auto a = scene_parameters(ref), b = scene_parameters(acc);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i], b[i]) << a[i].first;  // "accurate" is the default
  const Scene r = run_scene(acc);
  EXPECT_EQ(r.bed_material.E, ref.bed_material.E);
  EXPECT_EQ(r.time_dt_fraction, ref.time_dt_fraction);
  Scene fast = quick_scene();
  apply_setting(fast, "preset=fast");
  const auto params = scene_parameters(fast);
  std::map<std::string, std::string> p(params.begin(), params.end());
  EXPECT_EQ(p["preset"], "fast");
  EXPECT_EQ(p["numerics.stiffness_scale"], "0.01");
  EXPECT_EQ(p["numerics.frozen_far_field"], "false");
  EXPECT_EQ(run_scene(fast).bed_material.E, 0.01 * ref.bed_material.E);
  EXPECT_EQ(run_scene(fast).time_dt_fraction, ref.time_dt_fraction);
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(TradeCli, QuickStudyOnTheTinyBedWritesTheTableWithTheCostsTheStepRulesImply) {
  const fs::path dir = fs::temp_directory_path() / ("qs-trade-" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "tiny.toml") << "name = \"tiny\"\n[bed]\ncount = 150\nwidth = 0.04\n"
                                      "[bed.material]\nE = 3.37e8\n[wall.material]\nE = 3.37e8\n"
                                      "[settle]\nspeed = 1e-3\nmax_time = 1.0\nreequilibrate_time = 0.05\n"
                                      "[run]\nmax_time = 0.05\n"
                                      "[output]\nframe_interval = 1e-2\nkinematics_interval = 5e-4\n"
                                      "checkpoint_interval = 0.01\n[render]\nenabled = false\n";
  auto run = [&](const std::string& args) {
    const std::string cmd = "cd " + dir.string() + " && " + QS_BINARY + " " + args + " > out.txt 2>&1";
    const int st = std::system(cmd.c_str());
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  };
  ASSERT_EQ(run("trade tiny.toml --quick -q -o study"), 0) << slurp(dir / "out.txt");
  // the table: one row per variant (one case), the reference against itself at cost 1, error 0
  std::ifstream in(dir / "study" / "trade.csv");
  std::string line;
  std::getline(in, line);
  std::map<std::string, std::vector<std::string>> rows;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::string cur;
    bool q = false;
    for (char c : line) {
      if (c == '"')
        q = !q;
      else if (c == ',' && !q)
        f.push_back(cur), cur.clear();
      else
        cur += c;
    }
    f.push_back(cur);
    rows[f[0]] = f;
  }
  ASSERT_EQ(rows.size(), 5u) << slurp(dir / "study" / "trade.md");
  EXPECT_EQ(std::stod(rows["reference"][5]), 1.0);
  EXPECT_EQ(std::stod(rows["reference"][7]), 0.0);
  // E x 0.01 at the Rayleigh rule: 10x fewer steps; 0.35 t_R instead of 0.2: 0.2 / 0.35
  EXPECT_NEAR(std::stod(rows["E=0.01"][5]), 0.1, 0.002);
  EXPECT_NEAR(std::stod(rows["dt=0.35"][5]), 0.2 / 0.35, 0.002);
  EXPECT_EQ(std::stod(rows["frozen=4"][5]), 1.0);  // the same steps (the saving is in the wall time)
  // another frame interval steps exactly as the reference: error 0, the final state hashes equal
  EXPECT_EQ(std::stod(rows["frames=0.005"][5]), 1.0);
  EXPECT_EQ(std::stod(rows["frames=0.005"][7]), 0.0);
  EXPECT_NE(slurp(dir / "study" / "trade.md")
                .find("the reference's trajectory bit for bit (1 of 1 final state hashes equal)"),
            std::string::npos)
      << slurp(dir / "study" / "trade.md");
  EXPECT_TRUE(fs::file_size(dir / "study" / "pareto.png") > 1000);
  // again: every case is finished, nothing runs, the same table
  const std::string table = slurp(dir / "study" / "trade.csv");
  ASSERT_EQ(run("trade tiny.toml --quick -q -o study --no-plot"), 0) << slurp(dir / "out.txt");
  EXPECT_EQ(slurp(dir / "study" / "trade.csv"), table);
  // run --preset: the run's /parameters say which preset and values it used; a bad name is refused
  ASSERT_EQ(run("run tiny.toml --preset fast -o fast -q --set run.max_time=0.005"), 0) << slurp(dir / "out.txt");
  ASSERT_EQ(run("info fast/run.h5"), 0);
  EXPECT_NE(slurp(dir / "out.txt").find("preset = fast"), std::string::npos) << slurp(dir / "out.txt");
  EXPECT_NE(slurp(dir / "out.txt").find("numerics.stiffness_scale = 0.01"), std::string::npos);
  EXPECT_EQ(run("run tiny.toml --preset quick --no-output"), 2);
  EXPECT_NE(slurp(dir / "out.txt").find("'preset'"), std::string::npos) << slurp(dir / "out.txt");
  // a bad variant name is refused, naming the variants
  EXPECT_EQ(run("trade tiny.toml --quick -o study --only dt=7"), 2);
  EXPECT_NE(slurp(dir / "out.txt").find("dt=0.35"), std::string::npos) << slurp(dir / "out.txt");
  fs::remove_all(dir);
}

TEST(Trade, RowsCompareEachCaseWithTheReferenceCase) {
  const std::vector<TradeVariant> v = {{"reference", "reference", "accurate", {}}, {"E=0.1", "E", "0.1", {}}};
  std::vector<TradeCase> c(3);
  c[0] = {"reference", "2", "35", "arrested", "finished", 0.10, 0.5, -1, 0.3, 1000, 10, 801, ""};
  c[1] = {"E=0.1", "2", "35", "arrested", "finished", 0.11, 0.45, -1, 0.33, 316, 4, 801, ""};
  c[2] = {"E=0.1", "3.5", "35", "arrested", "finished", 0.2, 0.8, -1, 0.6, 300, 3, 801, ""};  // no reference
  const auto rows = trade_rows(v, c);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1].variant, "E=0.1");
  EXPECT_NEAR(rows[1].cost_steps, 0.316, 1e-12);
  EXPECT_NEAR(rows[1].cost_wall, 0.4, 1e-12);
  EXPECT_NEAR(rows[1].err_zmax, 0.1, 1e-12);
  EXPECT_NEAR(rows[1].err_vpeak, -0.1, 1e-12);
  EXPECT_NEAR(rows[1].err_stop, 0.1, 1e-12);
  EXPECT_FALSE(rows[1].has_vt);
  EXPECT_TRUE(rows[1].same_regime);
  EXPECT_EQ(rows[1].n, 1);
  EXPECT_EQ(rows[1].se_zmax, 0.0) << "one run a side: no standard error";
}

TEST(Trade, EnsemblesCompareTheirMeansWithTheStandardErrorOfTheDifference) {
  const std::vector<TradeVariant> v = {{"reference", "reference", "accurate", {}}, {"E=0.1", "E", "0.1", {}}};
  std::vector<TradeCase> c;
  // the reference: Z_max 0.09, 0.10, 0.11 (mean 0.10, sd 0.01); the variant: 0.11, 0.12, 0.13, one of
  // them with another regime
  const double zr[] = {0.09, 0.10, 0.11}, zv[] = {0.11, 0.12, 0.13};
  const char* m[] = {"0", "-0.01", "0.01"};
  for (int k = 0; k < 3; ++k) {
    c.push_back({"reference", "2", "35", "arrested", "finished", zr[k], 0.5, -1, 0.3, 1000, 10, 801, m[k]});
    c.push_back(
        {"E=0.1", "2", "35", k == 2 ? "terminal" : "arrested", "finished", zv[k], 0.6, -1, 0.3, 250, 2, 801, m[k]});
  }
  c.push_back({"E=0.1", "2", "35", "arrested", "failed", 0.5, 0.6, -1, 0.3, 250, 2, 801, "0.02"});  // not counted
  const auto rows = trade_rows(v, c);
  ASSERT_EQ(rows.size(), 2u);
  const TradeRow& r = rows[1];
  EXPECT_EQ(r.n, 3);
  EXPECT_EQ(r.n_ref, 3);
  EXPECT_NEAR(r.err_zmax, 0.2, 1e-12);                           // 0.12 / 0.10 - 1
  EXPECT_NEAR(r.se_zmax, std::sqrt(2 * 1e-4 / 3) / 0.1, 1e-12);  // sqrt(0.01^2/3 + 0.01^2/3) / 0.10
  EXPECT_NEAR(r.noise_zmax, 0.1, 1e-12);                         // the reference's sd / mean
  EXPECT_NEAR(r.err_vpeak, 0.2, 1e-12);
  EXPECT_NEAR(r.cost_steps, 0.25, 1e-12);
  EXPECT_EQ(r.regime, "arrested");
  EXPECT_TRUE(r.same_regime);
  EXPECT_EQ(r.regime_agree, 2);
  const std::string md = trade_markdown(rows);
  EXPECT_NE(md.find("| E=0.1 | 2, 35 | 3 / 3 |"), std::string::npos) << md;
  EXPECT_NE(md.find("2 of 3 members"), std::string::npos) << md;
  EXPECT_NE(md.find("| yes |"), std::string::npos) << md;  // 20 % against an SE of 8.2 %
}

// A lever that breaks (E x 0.001 crushes grains under the zeta = 3.5 intruder): its failed runs are
// in no row, so trade.md lists them per case with the first reason, and they count as ended: a
// variant whose runs all ended is not "not finished yet"
TEST(Trade, FailedRunsAreListedPerCaseWithTheirReasonAndCountAsEnded) {
  const std::vector<TradeVariant> v = {{"reference", "reference", "accurate", {}}, {"E=0.001", "E", "0.001", {}}};
  std::vector<TradeCase> c;
  for (const char* zeta : {"2", "3.5"})
    for (const char* m : {"0", "-0.01"}) {
      c.push_back({"reference", zeta, "35", "arrested", "finished", 0.10, 0.5, -1, 0.3, 1000, 10, 801, m});
      TradeCase f{"E=0.001", zeta, "35", "", "failed", 0, 0, -1, 0, 0, 0, 801, m};
      f.reason = std::string("quicksand: numerical failure: step ") + m + "; the time step is within its limit";
      if (std::string(zeta) == "2" && std::string(m) == "0")
        f = {"E=0.001", zeta, "35", "arrested", "finished", 0.12, 0.5, -1, 0.3, 50, 1, 801, m};
      c.push_back(f);
    }
  const auto rows = trade_rows(v, c);
  ASSERT_EQ(rows.size(), 3u) << "the reference's two cases and E=0.001's one finished run";
  const std::string md = trade_markdown(rows, v, c);
  EXPECT_NE(
      md.find("Failed runs (the lever's numerics broke there; they are in no row above):\n"
              "- E=0.001 at zeta 2, psi 35: 1 of 2 runs failed; the first: quicksand: numerical failure: step "
              "-0.01\n"
              "- E=0.001 at zeta 3.5, psi 35: 2 of 2 runs failed; the first: quicksand: numerical failure: step 0\n"),
      std::string::npos)
      << md;
  EXPECT_EQ(md.find("Not finished yet"), std::string::npos) << "all 4 runs ended: " << md;
  c.pop_back();  // one run not ended yet
  EXPECT_NE(trade_markdown(trade_rows(v, c), v, c).find("E=0.001 (3 of 4 runs)"), std::string::npos);
}

// Each Pareto point names its setting; a preset that is a lever's value (fast = E x 0.01) lands on
// the same place, and the two share one label there instead of overprinting
TEST(Trade, ParetoPointsAreLabelledAndCoincidingOnesShareOneLabel) {
  const std::vector<TradeVariant> v = {{"reference", "reference", "accurate", {}},
                                       {"preset=fast", "presets", "fast", {}},
                                       {"E=0.01", "stiffness E x", "0.01", {}},
                                       {"E=0.1", "stiffness E x", "0.1", {}}};
  std::vector<TradeCase> c;
  for (const char* m : {"0", "-0.01"}) {
    c.push_back({"reference", "2", "35", "arrested", "finished", 0.10, 0.5, -1, 0.3, 1000, 10, 801, m});
    c.push_back({"preset=fast", "2", "35", "arrested", "finished", 0.11, 0.5, -1, 0.3, 100, 1, 801, m});
    c.push_back({"E=0.01", "2", "35", "arrested", "finished", 0.11, 0.5, -1, 0.3, 100, 1, 801, m});
    c.push_back({"E=0.1", "2", "35", "arrested", "finished", 0.105, 0.5, -1, 0.3, 300, 3, 801, m});
  }
  const auto panels = pareto_panels(v, trade_rows(v, c));
  ASSERT_EQ(panels.size(), 1u);
  std::vector<std::string> labels;
  for (const Series& s : panels[0].series)
    if (s.markers)
      for (const std::string& l : s.point_labels) labels.push_back(l);
  EXPECT_EQ(labels, (std::vector<std::string>{"accurate", "fast, 0.01", "", "0.1"}));
}

// Levers without runs yet take no colour: with the study's 17 levers of which a few have runs,
// the drawn ones (and the scatter line) are all told apart (the 8k Pareto drew the frame interval
// in the stiffness's green while eight levers had no rows)
TEST(Trade, LeversWithoutRunsTakeNoColourSoTheDrawnOnesDiffer) {
  std::vector<TradeVariant> v = {{"reference", "reference", "accurate", {}}};
  const auto name = [](int k) { return std::string(1, char('a' + k)); };  // (no "v" + to_string: GCC 12's -Wrestrict)
  for (int k = 0; k < 16; ++k) v.push_back({name(k), "lever " + name(k), "1", {}});
  std::vector<TradeCase> c;
  for (const char* m : {"0", "-0.01"}) {
    c.push_back(
        {"reference", "2", "35", "arrested", "finished", m[0] == '0' ? 0.10 : 0.11, 0.5, -1, 0.3, 1000, 10, 801, m});
    for (int k : {1, 5, 9, 13, 15})  // every fourth lever has runs, the last ones beyond the palette's 10
      c.push_back({name(k), "2", "35", "arrested", "finished", 0.11 + 0.002 * k, 0.5, -1, 0.3, 500, 5, 801, m});
  }
  const auto panels = pareto_panels(v, trade_rows(v, c));
  ASSERT_EQ(panels.size(), 1u);
  std::map<int, std::string> by_color;
  int drawn = 0;
  for (const Series& s : panels[0].series) {
    if (s.label.empty()) continue;  // error bars take their lever's colour
    ++drawn;
    const auto [it, fresh] = by_color.emplace(s.color % 10, s.label);
    EXPECT_TRUE(fresh) << s.label << " has the colour of " << it->second;
  }
  EXPECT_EQ(drawn, 7) << "the reference, 5 levers and the scatter line";
}

TEST(Trade, AVariantWithFewerRunsThanTheReferenceIsMarkedPartialInTheTableAndDrawnHollow) {
  const std::vector<TradeVariant> v = {
      {"reference", "reference", "accurate", {}}, {"E=0.1", "E", "0.1", {}}, {"E=0.01", "E", "0.01", {}}};
  std::vector<TradeCase> c;
  for (const char* psi : {"35", "100"})
    for (const char* m : {"0", "-0.01"}) {  // the reference and E=0.1: 2 cases x 2 members
      c.push_back({"reference", "2", psi, "arrested", "finished", 0.10, 0.5, -1, 0.3, 1000, 10, 801, m});
      c.push_back({"E=0.1", "2", psi, "arrested", "finished", 0.11, 0.5, -1, 0.3, 300, 3, 801, m});
    }
  c.push_back({"E=0.01", "2", "35", "arrested", "finished", 0.13, 0.5, -1, 0.3, 100, 1, 801, "0"});  // 1 of 4
  c.push_back({"E=0.01", "2", "100", "", "interrupted", 0, 0, -1, 0, 0, 0, 801, "0"});
  const auto rows = trade_rows(v, c);
  ASSERT_EQ(rows.size(), 5u);
  const std::string md = trade_markdown(rows);
  EXPECT_NE(md.find("Not finished yet (their rows cover the runs that have finished; failed runs count as ended): "
                    "E=0.01 (1 of 4 runs)."),
            std::string::npos)
      << md;
  EXPECT_EQ(md.find("E=0.1 ("), std::string::npos) << "E=0.1 has all 4 runs: " << md;

  const auto panels = pareto_panels(v, rows);
  ASSERT_EQ(panels.size(), 1u);
  const Series* full = nullptr;
  const Series* partial = nullptr;
  for (const Series& s : panels[0].series) {
    if (s.label == "E") full = &s;
    if (s.label == "E, partial: 1 of 4 runs finished") partial = &s;
  }
  ASSERT_NE(full, nullptr);
  ASSERT_NE(partial, nullptr);
  EXPECT_FALSE(full->hollow);
  EXPECT_TRUE(partial->hollow && partial->markers);
  EXPECT_EQ(full->color, partial->color) << "one lever, one colour";
  ASSERT_EQ(full->x.size(), 1u);
  ASSERT_EQ(partial->x.size(), 1u);
  EXPECT_NEAR(full->y[0], 10.0, 1e-9);     // 0.11 against 0.10
  EXPECT_NEAR(partial->y[0], 30.0, 1e-9);  // 0.13 against 0.10, over the one case it has
  EXPECT_NEAR(partial->x[0], std::log10(0.1), 1e-12);
}

TEST(Trade, ANarrowedVariantIsCompleteAtItsOwnCasesAndAnExactOneComparesStateHashesMemberByMember) {
  std::vector<TradeVariant> v = {{"reference", "reference", "accurate", {}}, {"frames=0.05", "frames", "0.05", {}}};
  v[1].axes = {{"intruder.zeta", "[2]"}, {"intruder.psi", "[35]"}};
  v[1].exact = true;
  EXPECT_TRUE(trade_planned(v[1], "2", "35"));
  EXPECT_FALSE(trade_planned(v[1], "2", "100"));
  EXPECT_FALSE(trade_planned(v[1], "3.5", "35"));
  EXPECT_TRUE(trade_planned(v[0], "3.5", "100")) << "no axes: every case";
  TradeVariant two = v[1];
  two.axes = {{"intruder.psi", "[35, 100]"}};
  EXPECT_TRUE(trade_planned(two, "3.5", "100"));
  EXPECT_FALSE(trade_planned(two, "3.5", "10")) << "a value is matched whole, not as a prefix";
  two.axes = {{"intruder.zeta", "[ 3.50,\t2.0 ]"}};  // values compared as numbers, as the sweep does
  EXPECT_TRUE(trade_planned(two, "3.5", "35"));
  EXPECT_TRUE(trade_planned(two, "2", "35"));
  EXPECT_FALSE(trade_planned(two, "5", "35"));
  EXPECT_EQ(trade_list_items("[0, -0.01, \"a\"]"), (std::vector<std::string>{"0", "-0.01", "a"}));
  EXPECT_TRUE(trade_same_value("1e-3", "0.001"));
  EXPECT_FALSE(trade_same_value("linear", "hertz"));

  std::vector<TradeCase> c;
  const char* m[] = {"0", "-0.01", "0.01"};
  for (int k = 0; k < 3; ++k) {
    for (const char* psi : {"35", "100"}) {
      TradeCase r{"reference", "2", psi, "arrested", "finished", 0.1, 0.5, -1, 0.3, 1000, 10, 801, m[k]};
      r.state_hash = std::string(psi) + "-" + m[k];
      c.push_back(r);
    }
    TradeCase f{"frames=0.05", "2", "35", "arrested", "finished", 0.1, 0.5, -1, 0.3, 1000, 9, 801, m[k]};
    f.state_hash = k < 2 ? std::string("35-") + m[k] : "other";  // the third member differs
    c.push_back(f);
  }
  auto rows = trade_rows(v, c);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[2].hash_checked, 3);
  EXPECT_EQ(rows[2].hash_equal, 2);
  EXPECT_EQ(rows[0].hash_checked, 0) << "the reference is not checked against itself";
  const std::string md = trade_markdown(rows, v);
  EXPECT_NE(md.find("**not** the reference's trajectory (2 of 3 final state hashes equal)"), std::string::npos) << md;
  EXPECT_EQ(md.find("Not finished yet"), std::string::npos) << "3 of the 3 runs it plans: " << md;
  // without the variants, it would count the reference's 6 runs
  EXPECT_NE(trade_markdown(rows).find("frames=0.05 (3 of 6 runs)"), std::string::npos);
  bool narrowed_label = false;
  const auto panels = pareto_panels(v, rows);  // (kept: a range-for over a temporary's member dangles)
  ASSERT_EQ(panels.size(), 1u);
  for (const Series& s : panels[0].series) {
    EXPECT_FALSE(s.hollow) << s.label;
    narrowed_label |= s.label == "frames, at zeta = 2; psi = 35 only";
  }
  EXPECT_TRUE(narrowed_label);
  // a member without a hash is said so, not counted as checked
  c[2].state_hash.clear();
  rows = trade_rows(v, c);
  EXPECT_EQ(rows[2].hash_checked, 2);
  EXPECT_NE(trade_markdown(rows, v).find("1 of 3 runs had no hash to compare"), std::string::npos)
      << trade_markdown(rows, v);
  // the study's planned runs win over the reference's finished ones: a partial reference, and a
  // variant with no finished run, are named
  v[0].planned_runs = 12;
  v[1].planned_runs = 3;
  v.push_back({"dt=0.05", "time step", "0.05", {}});
  const std::string md2 = trade_markdown(rows, v);
  EXPECT_NE(md2.find("reference (6 of 12 runs)"), std::string::npos) << md2;
  EXPECT_NE(md2.find("No finished run to compare yet: dt=0.05."), std::string::npos) << md2;
}

TEST(Trade, AVariantStillRunningIsComparedWithTheReferencesSameReleasePositions) {
  const std::vector<TradeVariant> v = {{"reference", "reference", "accurate", {}}, {"dt=0.1", "dt", "0.1", {}}};
  std::vector<TradeCase> c;
  const double zr[] = {0.083, 0.094, 0.089};  // offsets 0, -0.01, +0.01: mean 0.0887, sd 0.0055
  const char* m[] = {"0", "-0.01", "0.01"};
  for (int k = 0; k < 3; ++k)
    c.push_back({"reference", "2", "35", "arrested", "finished", zr[k], 0.5, -1, 0.3, 1000, 10, 801, m[k]});
  c.push_back({"dt=0.1", "2", "35", "arrested", "finished", 0.0835, 0.5, -1, 0.3, 2000, 20, 801, "0"});
  const auto rows = trade_rows(v, c);
  ASSERT_EQ(rows.size(), 2u);
  const TradeRow& r = rows[1];
  EXPECT_NEAR(r.err_zmax, 0.0835 / 0.083 - 1, 1e-12) << "against offset 0, not the three-position mean";
  EXPECT_NEAR(r.cost_steps, 2.0, 1e-12);
  EXPECT_EQ(r.n, 1);
  EXPECT_EQ(r.n_ref, 3);
  const double sd =
      std::sqrt((std::pow(0.083 - 0.0886667, 2) + std::pow(0.094 - 0.0886667, 2) + std::pow(0.089 - 0.0886667, 2)) / 2);
  EXPECT_NEAR(r.se_zmax, std::sqrt(2 * sd * sd) / 0.083, 1e-6) << "one run a side: the ensemble's sd for both";
  EXPECT_NEAR(r.noise_zmax, sd / 0.0886667, 1e-5);
  EXPECT_EQ(rows[0].se_zmax, 0.0) << "the reference against itself has no error bar";
  EXPECT_NEAR(rows[0].noise_zmax, r.noise_zmax, 1e-15);
}

TEST(Trade, TheSpecsOfTheCommittedStudyAreWhatThisQuicksandWritesSoItResumes) {
  // docs/data/trade8k/study/specs holds the sweep files the 8k study was started with; a study
  // refuses to resume when a variant's text changed, so these must come out byte for byte but for
  // the opening comment (trade_spec_resumes: the specs written before it named the lever)
  const fs::path specs = fs::path(QS_SOURCE_DIR) / "docs" / "data" / "trade8k" / "study" / "specs";
  const Scene base = load_scene((fs::path(QS_SOURCE_DIR) / "examples" / "trade8k.toml").string());
  const auto variants = trade_variants(false, base);
  int compared = 0;
  for (const auto& e : fs::directory_iterator(specs)) {
    const std::string name = e.path().stem().string(), text = slurp(e.path());
    const auto v =
        std::find_if(variants.begin(), variants.end(), [&](const TradeVariant& t) { return t.name == name; });
    ASSERT_NE(v, variants.end()) << name << " is no longer a variant";
    const auto b = text.find("base = \"");
    ASSERT_NE(b, std::string::npos) << name;
    const std::string base_path = text.substr(b + 8, text.find('"', b + 8) - b - 8);  // as recorded
    const std::string now = trade_spec_text(*v, base_path, false, 3, 2 * base.bed_diameter);
    EXPECT_TRUE(trade_spec_resumes(text, now)) << name << ":\n" << text << "\nagainst\n" << now;
    const std::string what = name == "reference"
                                 ? "the reference (the accurate numerics) on the three cases (and zeta = 2, psi = 100)"
                                 : v->lever + " = " + v->label;
    EXPECT_EQ(now.substr(0, now.find('\n')), "# quicksand trade: " + what + " x the release positions")
        << "the header names the lever";
    ++compared;
  }
  EXPECT_GE(compared, 6);
}

TEST(Trade, ASpecResumesWhenOnlyItsOpeningCommentDiffers) {
  const std::string now = "# quicksand trade: time step (x t_R) = 0.5 x the release positions\nbase = \"b\"\n[vary]\n";
  EXPECT_TRUE(trade_spec_resumes(now, now));
  EXPECT_TRUE(trade_spec_resumes("# quicksand trade:  x the release positions\nbase = \"b\"\n[vary]\n", now));
  EXPECT_FALSE(trade_spec_resumes("# quicksand trade:  x the release positions\nbase = \"c\"\n[vary]\n", now))
      << "another base scene";
  EXPECT_FALSE(trade_spec_resumes("# another comment\nbase = \"b\"\n[vary]\n", now)) << "not a trade spec's header";
  EXPECT_FALSE(trade_spec_resumes("base = \"b\"\n[vary]\n", now));
  EXPECT_FALSE(trade_spec_resumes("# quicksand trade: x", now)) << "no body";
}

TEST(Trade, TheBedLeversFollowTheBaseSceneAndAreLeftOutForAGivenPacking) {
  Scene s = quick_scene();
  s.bed_count = 8000;
  s.bed_width = 0.24;
  const auto v = trade_variants(false, s);
  auto has = [&](const std::string& name) {
    return std::any_of(v.begin(), v.end(), [&](const TradeVariant& t) { return t.name == name; });
  };
  EXPECT_TRUE(has("width=0.12"));
  EXPECT_TRUE(has("depth=4000"));
  EXPECT_TRUE(has("depth=12000"));
  EXPECT_TRUE(has("seed=2"));
  EXPECT_TRUE(has("reequil=0.05") && has("reequil=0.5"));  // the re-equilibration time, either side of 0.2 s
  EXPECT_EQ(v.front().name, "reference");
  EXPECT_EQ(v[1].name, "preset=balanced");   // the presets run first
  EXPECT_EQ(v.back().name, "E=0.5_dt=0.5");  // appended last, so the earlier variants keep their order
  EXPECT_EQ(v[v.size() - 3].name, "kinematics=0.001");
  // the narrowed levers run where docs/trade.md says; the presets and the step halved everywhere
  auto get = [&](const std::string& name) {
    const auto it = std::find_if(v.begin(), v.end(), [&](const TradeVariant& t) { return t.name == name; });
    if (it == v.end()) ADD_FAILURE() << "no variant " << name;
    return it == v.end() ? TradeVariant{} : *it;
  };
  for (const char* n : {"preset=balanced", "preset=fast", "dt=0.1", "frozen=4", "law=linear", "seed=2"})
    EXPECT_TRUE(get(n).axes.empty()) << n;
  for (const char* n : {"skin=0.0005", "frozen=8", "frames=0.001", "dt=0.05"}) {
    EXPECT_TRUE(trade_planned(get(n), "2", "35")) << n;
    EXPECT_FALSE(trade_planned(get(n), "2", "100")) << n;
    EXPECT_FALSE(trade_planned(get(n), "3.5", "35")) << n;
  }
  EXPECT_TRUE(trade_planned(get("settle=1e-5"), "3.5", "35"));
  EXPECT_FALSE(trade_planned(get("settle=1e-5"), "3.5", "100"));
  EXPECT_TRUE(trade_planned(get("kinematics=0.001"), "3.5", "100"));
  EXPECT_FALSE(trade_planned(get("kinematics=0.001"), "2", "35"));
  EXPECT_TRUE(get("frames=0.05").exact);
  EXPECT_FALSE(get("skin=0.002").exact);
  s.bed_file = "beds/some.data";
  const auto g = trade_variants(false, s);
  EXPECT_TRUE(std::none_of(g.begin(), g.end(), [](const TradeVariant& t) {
    return t.name.rfind("width=", 0) == 0 || t.name.rfind("depth=", 0) == 0 || t.name.rfind("seed=", 0) == 0;
  }));
}

}  // namespace
}  // namespace qs
