// `urtrace paper`: the tables and the figures' data, read back from the parts' run directories
// (so a resumed study gives the same tables as an uninterrupted one), one function per table or
// figure group; then the claims (claims.cpp), the deviations and study.json, the index `urtrace
// report` renders.

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <map>
#include <thread>

#include <mujoco/mujoco.h>
#include <pagmo/config.hpp>

#include "study_writer.hpp"
#include "urtrace/io/run_directory.hpp"
#include "urtrace/version.hpp"

namespace urtrace::paper {
namespace {

// ---- environment -----------------------------------------------------------------------------

std::string first_line_with(const fs::path& file, const std::string& key) {
  std::ifstream in(file);
  for (std::string line; std::getline(in, line);)
    if (line.rfind(key, 0) == 0) {
      std::string v = line.substr(line.find_first_of(":=") + 1);
      v.erase(0, v.find_first_not_of(" \t\""));
      while (!v.empty() && (v.back() == '"' || v.back() == ' ')) v.pop_back();
      return v;
    }
  return "unknown";
}

json environment(int cores) {
  return {{"machine", first_line_with("/proc/cpuinfo", "model name")},
          {"cores", cores},
          {"hardware_threads", int(std::thread::hardware_concurrency())},
          {"os", first_line_with("/etc/os-release", "PRETTY_NAME")},
          {"mujoco", mj_version()},
          {"pagmo", PAGMO_VERSION},
          {"compiler", std::string("g++ ") + __VERSION__},
          {"urtrace", URTRACE_VERSION}};
}

json deviations() {
  const auto d = [](const char* topic, const char* paper, const char* urtrace,
                    const char* consequence) {
    return json{
        {"topic", topic}, {"paper", paper}, {"urtrace", urtrace}, {"consequence", consequence}};
  };
  return json::array(
      {d("Table 1 out of reach",
         "line (0.49, 0.49, pi/3) -> (0.69, 0.68, pi/3); the circle through (0.5, 0)",
         "paper-linear (0.45, -0.138) -> (0.45, 0.138) at z 0.3 m in 2 s; paper-circular radius "
         "0.4 m about (0.1, 0) from (0.5, 0) in 9 s; same durations, the line's length, tool down",
         "the line's end lies 0.97 m from the base axis, beyond the UR5's 0.85 m reach, and pi/3 "
         "reads as an angle; absolute errors and torques are not comparable entry by entry, the "
         "peak joint speeds differ (1.77 and 0.58 rad/s against 2.291 and 1.280)"),
       d("Algorithm 1's selection sign", "keeps the trial when fit_u > fit_x",
         "greedy selection f(u) <= f(x) (paper eq. 18)",
         "with the printed sign DE would keep the worse of two candidates of an error it "
         "minimises; urtrace follows eq. 18"),
       d("Table 2: bounds 0-0.0001, 99 Hz, 29 iterations",
         "feasible gain bounds 0-0.0001, master sampling 99 Hz, at most 29 iterations",
         "gains in [0, 10 000] (where Tables 4-5's values lie), control and MuJoCo at 1 kHz, "
         "Table 3's 50 generations of 30",
         "gains of at most 1e-4 cannot hold the arm against gravity; 99 Hz explicit control of "
         "this plant is unstable for the tuned gains; the budget is Table 3's"),
       d("Tables 4-5: three diagonal entries", "diag{a, b, c} per gain and fitness",
         "kp, kd, ki of all six joints: 18 gains (Tables 4-5 list all 18 per seed)",
         "the paper's three values cannot be assigned to six joints; urtrace tunes every joint"),
       d("kd bounds", "every gain in [0, 10 000]",
         "kd bounded by discrete-time stability: PDC 1000 / 200 / 200 / 30 / 30 / 30 (slaves per "
         "rad of the master), TDC 1000 / 1000 / 1000 / 150 / 150 / 150",
         "with kd in [0, 10 000] almost every candidate diverges (explicit damping needs "
         "kd dt / I < 2) and DE at the paper's budget found nothing near the hand gains"),
       d("Gravity feed-forward", "PDC-PID eqs. 1-5 without feed-forward",
         "gravity feed-forward G(q_ref) on in the shipped scenarios",
         "joints 2 and 3 carry 14-16 N m of gravity either way; compare_gravity tunes the "
         "paper's law without it at the same budget"),
       d("Eq. 10's sign", "F = grad |U|", "the descent follows -grad U",
         "a force along +grad U would climb the potential into the obstacle"),
       d("Eq. 19 replaced", "the APF fitness of eq. 19",
         "point mode L/L0 + 0.1 turning/pi + 100 max(0, margin - c_min)/margin (+10 + 10 e/L0 "
         "if the goal is not reached); contour mode deviation_mean/margin + the clearance "
         "penalty of the tool and of the whole arm along the bent contour (IK at every point; "
         "+100 unless every station converged and every point is in reach)",
         "eq. 19 is the field's force at one point (x, y), a vector and not a figure of a path: "
         "it cannot be minimised over the intensities as printed (it vanishes for k_r = k_a = "
         "k_o = 0 everywhere); tuned intensities (Table 7) are therefore not comparable in "
         "value, and smoothness is judged by the bending energy, which the fitness does not "
         "contain"),
       d("The GNRON factor", "U = k_r/rho_s + 1/2 k_a rho_g^2 + sum k_o/rho_i",
         "every repulsive term times rho_g^2 (gnron_n = 2)",
         "the literal field's repulsion never vanishes, so the goal is not its minimum and the "
         "descent stops short of it"),
       d("Table 7's units and Fig. 12's scene", "intensities 1829, 4230, 2389; no coordinates",
         "paper-apf places a 50 mm obstacle between (0.45, -0.25) and (0.45, 0.25) at z 0.3 m, "
         "in metres",
         "Table 7's values reach the goal in this scene under the GNRON factor (gnron_n = 2) "
         "and stop short of it in the literal field (gnron_n = 0); only the ratios "
         "k_r:k_a:k_o shape a path of fixed-length steps"),
       d("Figs. 14-15's cases", "PDC-PID, the APF alone, PDC-APF; no numbers",
         "PDC on the circle ignoring the sphere; the whole-arm APF from the circle's start to "
         "its point at 135 deg (past the sphere at 90 deg); PDC tracking the contour bent by the "
         "DE-tuned contour-following field (lift)",
         "deviations are compared over the APF's arc (0-135 deg); clearances are the whole "
         "arm's capsules against the sphere"),
       d("Traditional tuning", "'traditional methods' (trial and error, Ziegler-Nichols)",
         "closed-loop Ziegler-Nichols per joint in simulation (classic PID rules), clipped to "
         "the PDC tuning box, and the hand gains (trial and error)",
         "the plant has no damping, so a P-only joint oscillates without decay at every stable "
         "gain: the ultimate gain is the first stable one, a weak basis for the rules"),
       d("Inertias", "the UR5's", "solid cylinders with ur_description's radii and lengths",
         "no official inertia tensors exist for the CB3 arms; torques are approximations"),
       d("The plant", "a UR5 driven from MATLAB through ROS",
         "an ideal torque-controlled MuJoCo model at 1 kHz: no joint friction, no sensor noise, "
         "no delay, approximate inertias",
         "contour errors and torques are the model's, not a real arm's; what carries over is "
         "the comparison between controllers, fitnesses and tuners on one plant"),
       d("Joint friction and damping",
         "unstated; Table 6's torques of joints 1, 5, 6 are "
         "0.4-5.6 N m",
         "none (damping 0): joints 1, 5 and 6 need 0.005-0.4 N m, the inertia's alone",
         "those joints' torques are not comparable with Table 6; gravity sets joints 2 and 3's"),
       d("Steps in Figs. 9-10", "step responses to two configurations",
         "ramps by default (every joint arriving together, the slowest at its speed limit); "
         "`urtrace step --shape step` gives the true step, cut to the amplitude the robot can "
         "take",
         "a full-size true step saturates every joint's torque; a ramp's overshoot and settling "
         "are not a step's, and the true step's small amplitude is not the paper's"),
       d("The master-speed floor",
         "the slaves' derivative relative to the master's speed "
         "(eq. 4), undefined where the master rests",
         "|q_m'| floored at 0.2 rad/s in q_s'/q_m'",
         "near rest PDC's derivative term is bounded; the floor is a choice of urtrace's"),
       d("The timing law", "unstated",
         "a quintic along the contour's length (zero speed and "
         "acceleration at both ends)",
         "the contour's speed profile, and so its peak joint speeds, differ from the paper's"),
       d("Table 6's contour error", "one e_c per cell, undefined (mean or maximum)",
         "both the mean and the maximum of the exact distance of the flange from the contour",
         "which of the two the paper prints is unknown; both are reported"),
       d("The paper's typos",
         "Table 6's non-linear ISE e_c 2.32x10^6; Table 3's row "
         "'magnetic moment 1 erg/G = 1 emu'; Fig. 12's caption citing "
         "Table 6 for the APF's parameters",
         "read as 2.32x10^-6, ignored, and Table 7",
         "none beyond the reading: they are evident slips")});
}

// ---- tables and figures ----------------------------------------------------------------

// the tuned gains of a tuning's summary within 5 % of its box's width of a bound: "kp2 upper"
std::string gains_at_bound(const json& s) {
  std::string out;
  // at(): a part's summary without a field is an error that names it, not undefined behaviour
  const json& box = s.at("tuning").at("bounds");
  for (const char* g : {"kp", "kd", "ki"})
    for (std::size_t j = 0; j < 6; ++j) {
      const double v = s.at("gains").at(g).at(j).get<double>(),
                   lo = box.at("lower").at(g).at(j).get<double>(),
                   hi = box.at("upper").at(g).at(j).get<double>(), margin = 0.05 * (hi - lo);
      const char* side = v >= hi - margin ? "upper" : v <= lo + margin ? "lower" : nullptr;
      if (side)
        out += (out.empty() ? "" : "; ") + std::string(g) + std::to_string(j + 1) + " " + side;
    }
  return out;
}

// Tables 4-5 and 6: the DE-tuned PDC-PID gains, contour errors and mean torques per seed
void gain_tables(Study& st, Evidence& ev) {
  const int S = st.seeds;
  const std::vector<std::string>& contours = kContours;
  const std::vector<std::string>& fitnesses = kFitnesses;
  auto& cells = ev.cells;
  Table t6;
  t6.header = {"contour", "fitness", "seed", "ec_mean_m", "ec_max_m"};
  for (int j = 1; j <= 6; ++j) t6.header.push_back("tau_mean_abs_Nm_j" + std::to_string(j));
  t6.header.push_back("part");
  std::vector<std::pair<std::string, std::string>> gain_sources{
      {"best_fitness", "/tuning/best_fitness"}};
  for (const char* g : {"kp", "kd", "ki"})
    for (int j = 0; j < 6; ++j)
      gain_sources.emplace_back(std::string(g) + "_j" + std::to_string(j + 1),
                                "/gains/" + std::string(g) + "/" + std::to_string(j));
  for (const std::string& contour : contours) {
    Table t;
    t.header = {"fitness", "seed"};
    for (const auto& [column, pointer] : gain_sources) t.header.push_back(column);
    t.header.push_back("at_bound");
    t.header.push_back("part");
    for (const std::string& f : fitnesses)
      for (int seed = 1; seed <= S; ++seed) {
        const std::string part = tune_name(contour, f, "de", "pdc", seed);
        const json& s = st.summary(part);
        std::vector<std::string> row{f, std::to_string(seed),
                                     num(s["tuning"]["best_fitness"].get<double>())};
        for (const char* g : {"kp", "kd", "ki"})
          for (int j = 0; j < 6; ++j) row.push_back(num(s["gains"][g][j].get<double>()));
        row.push_back(gains_at_bound(s));
        row.push_back(part);
        t.rows.push_back(row);
        const json& m = s["metrics"];
        GainCell& c = cells[contour][f];
        c.best.push_back(s["tuning"]["best_fitness"].get<double>());
        c.ec_mean.push_back(m["ec_mean_m"].get<double>());
        c.ec_max.push_back(m["ec_max_m"].get<double>());
        c.iae.push_back(m["iae"].get<double>());
        Joints tau;
        for (int j = 0; j < 6; ++j) tau[j] = m["tau_mean_abs_Nm"][j].get<double>();
        c.tau.push_back(tau);
        c.tau_sum.push_back(tau.sum());
        std::vector<std::string> r6{contour, f, std::to_string(seed), num(c.ec_mean.back()),
                                    num(c.ec_max.back())};
        for (int j = 0; j < 6; ++j) r6.push_back(num(tau[j]));
        r6.push_back(part);
        t6.rows.push_back(r6);
      }
    const bool linear = contour == "linear";
    st.table(linear ? "table4" : "table5",
             std::string("Table ") + (linear ? "4" : "5") + ": DE-tuned PDC-PID gains, " + contour +
                 " contour",
             "kp, kd, ki of every joint (the paper prints three diagonal entries) tuned by the "
             "paper's DE under ISE, IAE and MSDAE, one row per seed; best_fitness in m^2 s, m s, "
             "m; at_bound: the gains within 5 % of the box's width of one of its bounds (the box "
             "may have held the tuner back there)",
             st.command(tune_name(contour, "iae", "de", "pdc", 1)), t,
             {{"part_column", "part"}, {"sources", sources_for(gain_sources)}});
  }
  std::vector<std::pair<std::string, std::string>> t6_sources{{"ec_mean_m", "/metrics/ec_mean_m"},
                                                              {"ec_max_m", "/metrics/ec_max_m"}};
  for (int j = 0; j < 6; ++j)
    t6_sources.emplace_back("tau_mean_abs_Nm_j" + std::to_string(j + 1),
                            "/metrics/tau_mean_abs_Nm/" + std::to_string(j));
  st.table("table6", "Table 6: contour error and mean torque per joint",
           "the DE-tuned gains' rollout: e_c is the exact distance of the flange from the contour, "
           "its mean and its max over the run; mean |tau| per joint (gravity included)",
           st.command(tune_name("linear", "ise", "de", "pdc", 1)), t6,
           {{"part_column", "part"}, {"sources", sources_for(t6_sources)}});
  Table t6m;
  t6m.header = {"contour", "fitness", "seeds", "ec_mean_m", "ec_max_m"};
  for (int j = 1; j <= 6; ++j) t6m.header.push_back("tau_mean_abs_Nm_j" + std::to_string(j));
  Table& fig8 = ev.fig8;
  fig8.header = {"case", "joint", "tau_mean_abs_Nm"};
  for (const std::string& contour : contours)
    for (const std::string& f : fitnesses) {
      const GainCell& c = cells[contour][f];
      std::vector<std::string> r{contour, f, std::to_string(S), num(median(c.ec_mean)),
                                 num(median(c.ec_max))};
      for (int j = 0; j < 6; ++j) {
        std::vector<double> v;
        for (const Joints& t : c.tau) v.push_back(t[j]);
        r.push_back(num(median(v)));
        fig8.rows.push_back({contour + " " + upper(f), std::to_string(j + 1), num(median(v))});
      }
      t6m.rows.push_back(r);
    }
  st.table("table6_median", "Table 6, medians over the seeds",
           "the median over the seeds of each column of table6",
           st.command(tune_name("linear", "ise", "de", "pdc", 1)), t6m);
}

// Figs. 3-4: fitness against evaluations, median and band over the seeds
void convergence_figures(Study& st) {
  const int S = st.seeds;
  const std::vector<std::string>& contours = kContours;
  const std::vector<std::string>& fitnesses = kFitnesses;
  for (const std::string& contour : contours) {
    Table band;
    for (const std::string& f : fitnesses) {
      std::vector<std::string> ps;
      for (int seed = 1; seed <= S; ++seed) ps.push_back(tune_name(contour, f, "de", "pdc", seed));
      band = history_band(st, ps, "fitness", upper(f), "best", band);
    }
    const bool linear = contour == "linear";
    st.figure(linear ? "fig3" : "fig4",
              std::string("Fig. ") + (linear ? "3" : "4") + ": DE convergence, " + contour,
              "best fitness so far against evaluations: median over " + std::to_string(S) +
                  " seeds with the min-max band, per fitness (each in its own unit)",
              st.command(tune_name(contour, "iae", "de", "pdc", 1)), band,
              {{"type", "band"},
               {"x", "evaluations"},
               {"y", {"median"}},
               {"band", {"lo", "hi"}},
               {"group", "fitness"},
               {"log_y", true}});
  }
}

// Figs. 5-8: contour error against time, desired and actual contours (seed 1), mean torques
void contour_figures(Study& st, const Evidence& ev) {
  const fs::path& root = st.root;
  const std::vector<std::string>& contours = kContours;
  const std::vector<std::string>& fitnesses = kFitnesses;
  {
    Table fig5;
    fig5.header = {"case", "t_s", "ec_m"};
    std::map<std::string, Table> paths;  // Figs. 6-7, written after Fig. 5 (the paper's order)
    for (const std::string& contour : contours) {
      Table& path = paths[contour];
      path.header = {"case", "x_m", "y_m", "z_m"};
      for (const std::string& f : fitnesses) {
        const std::string part = tune_name(contour, f, "de", "pdc", 1);
        const Table log = read_csv(root / "parts" / part / "log.csv", 10);
        const int t = log.column("t_s"), ec = log.column("ec_m"), x = log.column("x_m"),
                  xd = log.column("xd_m");
        for (const auto& r : log.rows) {
          fig5.rows.push_back({contour + " " + upper(f), r[t], r[ec]});
          path.rows.push_back({upper(f), r[x], r[x + 1], r[x + 2]});
        }
        if (f == "ise")
          for (const auto& r : log.rows)
            path.rows.push_back({"desired", r[xd], r[xd + 1], r[xd + 2]});
      }
    }
    st.figure("fig5", "Fig. 5: contour error against time",
              "e_c of the DE-tuned gains of seed 1 under each fitness, both contours, every 10 ms",
              st.command(tune_name("linear", "iae", "de", "pdc", 1)), fig5,
              {{"type", "lines"}, {"x", "t_s"}, {"y", {"ec_m"}}, {"group", "case"}});
    for (const std::string& contour : contours) {
      const Table& path = paths[contour];
      const bool linear = contour == "linear";
      st.figure(linear ? "fig6" : "fig7",
                std::string("Fig. ") + (linear ? "6" : "7") + ": desired and actual " + contour +
                    " contour",
                "the flange (MuJoCo's site) under the DE-tuned gains of seed 1, every 10 ms; the "
                "errors are micrometres, so the curves overlap at this scale",
                st.command(tune_name(contour, "ise", "de", "pdc", 1)), path,
                {{"type", "path3d"}, {"x", "x_m"}, {"y", "y_m"}, {"z", "z_m"}, {"group", "case"}});
    }
    st.figure("fig8", "Fig. 8: mean torques",
              "median over the seeds of mean |tau| per joint for each contour and fitness",
              st.command(tune_name("linear", "iae", "de", "pdc", 1)), ev.fig8,
              {{"type", "bars"}, {"x", "joint"}, {"y", {"tau_mean_abs_Nm"}}, {"group", "case"}});
  }
}

// Figs. 9-10 and the overshoot claim's figures: the step responses
void step_results(Study& st, Evidence& ev) {
  const int S = st.seeds;
  const fs::path& root = st.root;
  const std::vector<std::string>& contours = kContours;
  Table steps;
  steps.header = {"part",           "config",          "gains",
                  "controller",     "joint",           "overshoot_pct",
                  "peak_error_rad", "settling_time_s", "residual_speed_rad_s"};
  double& hand_overshoot = ev.hand_overshoot;
  double* tuned_overshoot = ev.tuned_overshoot;
  const auto step_rows = [&](const std::string& part, int config, const std::string& gains,
                             const std::vector<std::string>& controllers) {
    const json& s = st.summary(part);
    double worst = 0;
    for (const std::string& c : controllers)
      for (const json& j : s[c]["joints"]) {
        steps.rows.push_back(
            {part, std::to_string(config), gains, c, std::to_string(j["joint"].get<int>()),
             num(j["overshoot_pct"].get<double>()), num(j["peak_error_rad"].get<double>()),
             j["settling_time_s"].is_null() ? std::string()
                                            : num(j["settling_time_s"].get<double>()),
             num(j["residual_speed_rad_s"].get<double>())});
        if (c == "pdc") worst = std::max(worst, j["overshoot_pct"].get<double>());
      }
    return worst;
  };
  for (int config : {1, 2})
    hand_overshoot = std::max(hand_overshoot, step_rows("step-c" + std::to_string(config), config,
                                                        "hand", {"pdc", "tdc"}));
  for (int seed = 1; seed <= S; ++seed)
    for (int k = 0; k < 2; ++k)
      for (int config : {1, 2}) {
        const std::string part =
            seed_part("step-c" + std::to_string(config) + "-" + contours[k] + "-tuned", seed);
        tuned_overshoot[k] =
            std::max(tuned_overshoot[k],
                     step_rows(part, config, "DE-tuned on " + contours[k] + " (IAE)", {"pdc"}));
      }
  st.table("steps", "Step responses: overshoot, peak error, settling",
           "configurations 1 and 2 of the paper (ramps the robot can follow) from the upright "
           "pose; hand gains under PDC and TDC, and the PDC gains DE tuned (IAE) on each contour",
           st.command("step-c1"), steps, {{"part_column", "part"}});
  for (int joint : {2, 3}) {
    Table fig;
    fig.header = {"case", "t_s", "q_ref_rad", "q_rad"};
    for (int config : {1, 2})
      for (const char* c : {"pdc", "tdc"}) {
        const Table log = read_csv(root / "parts" / ("step-c" + std::to_string(config)) /
                                       ("step_" + std::string(c) + ".csv"),
                                   5);
        const int t = log.column("t_s"), qd = log.column("qd" + std::to_string(joint) + "_rad"),
                  q = log.column("q" + std::to_string(joint) + "_rad");
        for (const auto& r : log.rows)
          fig.rows.push_back(
              {"config " + std::to_string(config) + " " + upper(c), r[t], r[qd], r[q]});
      }
    st.figure(joint == 2 ? "fig9" : "fig10",
              "Fig. " + std::string(joint == 2 ? "9" : "10") + ": step response of joint " +
                  std::to_string(joint),
              "reference and joint angle, configurations 1 and 2, hand gains, PDC and TDC",
              st.command("step-c1"), fig,
              {{"type", "step"}, {"x", "t_s"}, {"y", {"q_ref_rad", "q_rad"}}, {"group", "case"}});
  }
}

// Table 7, Figs. 11-13: the APF tuned by DE
void apf_results(Study& st) {
  const int S = st.seeds;
  const fs::path& root = st.root;
  {
    Table t7;
    t7.header = {"case",       "seed",       "k_r",     "k_a",           "k_o",
                 "kr_over_ka", "ko_over_ka", "fitness", "path_length_m", "min_clearance_m",
                 "status",     "part"};
    t7.rows.push_back({"paper", "", "1829", "4230", "2389", num(1829.0 / 4230), num(2389.0 / 4230),
                       "", "", "", "", ""});
    const auto row = [&](const std::string& name, const std::string& part,
                         const std::string& seed) {
      const json& s = st.summary(part);
      const json& f = s["field"];
      const double kr = f["k_r"], ka = f["k_a"], ko = f["k_o"];
      t7.rows.push_back({name, seed, num(kr), num(ka), num(ko), num(kr / ka), num(ko / ka),
                         num(s["fitness"].get<double>()), num(s["path_length_m"].get<double>()),
                         num(s["min_clearance_m"].get<double>()), s["status"].get<std::string>(),
                         part});
    };
    row("Table 7 in paper-apf", "apf-table7", "");
    for (int seed = 1; seed <= S; ++seed)
      row("DE-tuned", seed_part("apf-tune", seed), std::to_string(seed));
    st.table("table7", "Table 7: APF intensities",
             "Table 7's printed values, the same in urtrace's paper-apf scene, and DE's per seed; "
             "with fixed-length steps only the ratios change the path",
             st.command("apf-tune-s1"), t7,
             {{"part_column", "part"},
              {"sources", sources_for({{"k_r", "/field/k_r"},
                                       {"k_a", "/field/k_a"},
                                       {"k_o", "/field/k_o"},
                                       {"fitness", "/fitness"},
                                       {"path_length_m", "/path_length_m"},
                                       {"min_clearance_m", "/min_clearance_m"},
                                       {"status", "/status"}})}});
    Table fig11;
    std::vector<std::string> ps;
    for (int seed = 1; seed <= S; ++seed) ps.push_back(seed_part("apf-tune", seed));
    fig11 = history_band(st, ps, "series", "best", "best");
    fig11 = history_band(st, ps, "series", "mean", "mean", fig11);
    st.figure("fig11", "Fig. 11: APF-DE best and mean fitness per generation",
              "median over the seeds with the min-max band", st.command("apf-tune-s1"), fig11,
              {{"type", "band"},
               {"x", "generation"},
               {"y", {"median"}},
               {"band", {"lo", "hi"}},
               {"group", "series"},
               {"log_y", true}});
    Table fig12;
    fig12.header = {"case", "s", "x_m", "y_m", "z_m"};
    for (const auto& [name, part] : std::vector<std::pair<std::string, std::string>>{
             {"DE-tuned (seed 1)", "apf-tune-s1"}, {"Table 7", "apf-table7"}}) {
      const Table p = read_csv(root / "parts" / part / "path.csv");
      for (const auto& r : p.rows) fig12.rows.push_back({name, r[0], r[1], r[2], r[3]});
    }
    st.figure("fig12", "Fig. 12: the APF path and the obstacle",
              "the planar path with DE's intensities (seed 1) and with Table 7's, in paper-apf",
              st.command("apf-tune-s1"), fig12,
              {{"type", "path3d"},
               {"x", "x_m"},
               {"y", "y_m"},
               {"z", "z_m"},
               {"group", "case"},
               {"obstacles_from", "parts/apf-tune-s1"}});
    Table fig13 = read_csv(root / "parts" / "apf-tune-s1" / "potential.csv");
    st.figure(
        "fig13", "Fig. 13: the potential surface",
        "the DE-tuned field (seed 1) on a grid in the plane of the scene, as log10 of the "
        "potential (on a linear scale the obstacle's peak makes the rest one colour)",
        st.command("apf-tune-s1"), fig13,
        {{"type", "surface"}, {"x", "x_m"}, {"y", "y_m"}, {"z", "potential"}, {"log_z", true}});
  }
}

// Figs. 14-15: the three cases on the circle with a sphere on it
void obstacle_cases(Study& st, Evidence& ev) {
  const int S = st.seeds;
  const fs::path& root = st.root;
  std::vector<double>& pdcapf_arc_mean = ev.pdcapf_arc_mean;
  std::vector<double>& pdcapf_clearance = ev.pdcapf_clearance;
  double& apf_arc_mean = ev.apf_arc_mean;
  double& ignore_clearance = ev.ignore_clearance;
  {
    Table cases;
    cases.header = {"case",
                    "seed",
                    "min_clearance_m",
                    "deviation_max_m",
                    "deviation_mean_m",
                    "arc_deviation_max_m",
                    "arc_deviation_mean_m",
                    "part"};
    const auto row = [&](const std::string& name, const std::string& part,
                         const std::string& seed) {
      const json& e = st.record(part)["extra"];
      const json& d = e["deviation"];
      cases.rows.push_back({name, seed, num(e["clearance"]["min_clearance_m"].get<double>()),
                            num(d["deviation_max_m"].get<double>()),
                            num(d["deviation_mean_m"].get<double>()),
                            num(d["arc_deviation_max_m"].get<double>()),
                            num(d["arc_deviation_mean_m"].get<double>()), part});
      return e;
    };
    ignore_clearance =
        row("PDC-PID ignoring the obstacle", "pdc-ignore", "")["clearance"]["min_clearance_m"];
    apf_arc_mean = row("APF alone (whole arm)", "apf", "")["deviation"]["arc_deviation_mean_m"];
    for (int seed = 1; seed <= S; ++seed) {
      const json e =
          row("PDC-APF (DE-tuned field)", seed_part("pdc-apf", seed), std::to_string(seed));
      pdcapf_arc_mean.push_back(e["deviation"]["arc_deviation_mean_m"]);
      pdcapf_clearance.push_back(e["clearance"]["min_clearance_m"]);
    }
    const std::string x = "part.json:/extra/";
    st.table("fig14_15_cases", "Figs. 14-15: clearance and deviation of the three cases",
             "whole-arm minimum clearance to the sphere (capsules, every sample) and the flange's "
             "deviation from the circle, over the whole path and over the APF's arc 0-135 deg",
             st.command("pdc-apf-s1"), cases,
             {{"part_column", "part"},
              {"sources",
               sources_for({{"min_clearance_m", x + "clearance/min_clearance_m"},
                            {"deviation_max_m", x + "deviation/deviation_max_m"},
                            {"deviation_mean_m", x + "deviation/deviation_mean_m"},
                            {"arc_deviation_max_m", x + "deviation/arc_deviation_max_m"},
                            {"arc_deviation_mean_m", x + "deviation/arc_deviation_mean_m"}})}});
    Table fig14;
    fig14.header = {"case", "x_m", "y_m", "z_m"};
    for (const auto& [name, part] : std::vector<std::pair<std::string, std::string>>{
             {"PDC-PID ignoring the obstacle", "pdc-ignore"}, {"PDC-APF (seed 1)", "pdc-apf-s1"}}) {
      const Table log = read_csv(root / "parts" / part / "log.csv", 10);
      const int c = log.column("x_m");
      for (const auto& r : log.rows) fig14.rows.push_back({name, r[c], r[c + 1], r[c + 2]});
    }
    const Table apf = read_csv(root / "parts" / "apf" / "path.csv");
    for (const auto& r : apf.rows) fig14.rows.push_back({"APF alone", r[1], r[2], r[3]});
    st.figure("fig14", "Fig. 14: the tool's paths in the three cases",
              "PDC-PID on the circle through the sphere, the whole-arm APF to the point at 135 "
              "deg, and PDC tracking the contour the DE-tuned field bent over the sphere",
              st.command("pdc-apf-s1"), fig14,
              {{"type", "path3d"},
               {"x", "x_m"},
               {"y", "y_m"},
               {"z", "z_m"},
               {"group", "case"},
               {"obstacles_from", "parts/pdc-apf-plan-s1"}});
    st.figure("fig15", "Fig. 15: the UR5 in the three cases (3D replay)",
              "the arm's joint trajectories replayed; the table under the view gives each case's "
              "whole-arm clearance and deviation",
              st.command("pdc-apf-s1"), cases,
              {{"type", "replay3d"},
               {"csv", "tables/fig14_15_cases.csv"},
               {"runs", {"parts/pdc-ignore", "parts/apf", "parts/pdc-apf-s1"}},
               {"labels", {"PDC-PID ignoring the obstacle", "APF alone", "PDC-APF"}},
               {"robot", "ur5"},
               {"obstacles_from", "parts/pdc-apf-plan-s1"}});
  }
}

// ---- comparisons over the seeds ----------------------------------------------------------

// Every pair compared: medians with their exact percentile-bootstrap intervals and a two-sided
// rank test (uncorrected; the claims are Holm-corrected).
struct Comparisons {
  Table table;
  Comparisons() {
    table.header = {"comparison", "metric",   "a",       "b",          "n_a",
                    "n_b",        "median_a", "ci_a_lo", "ci_a_hi",    "median_b",
                    "ci_b_lo",    "ci_b_hi",  "test",    "p_two_sided"};
  }
  void compare(const std::string& what, const std::string& metric, const std::string& name_a,
               const std::vector<double>& xa, const std::string& name_b,
               const std::vector<double>& xb) {
    const MedianInterval ma = bootstrap_median_ci(xa), mb = bootstrap_median_ci(xb);
    std::string test;
    double p;
    if (xb.size() == 1) {  // a deterministic method: the seeds' differences against its value
      std::vector<double> d;
      for (double v : xa) d.push_back(v - xb[0]);
      p = wilcoxon_signed_rank(d, Alternative::TwoSided).p;
      test = "Wilcoxon signed-rank of a - b";
    } else {
      p = mann_whitney_u(xa, xb, Alternative::TwoSided).p;
      test = "Mann-Whitney U";
    }
    table.rows.push_back({what, metric, name_a, name_b, std::to_string(xa.size()),
                          std::to_string(xb.size()), num(ma.median), num(ma.lo), num(ma.hi),
                          num(mb.median), num(mb.lo), num(mb.hi), test, num(p)});
  }
};

const std::vector<std::pair<std::string, std::string>>& run_sources() {
  static const std::vector<std::pair<std::string, std::string>> sources{
      {"best_iae", "/tuning/best_fitness"},
      {"ec_mean_m", "/metrics/ec_mean_m"},
      {"ec_max_m", "/metrics/ec_max_m"},
      {"elapsed_s", "/tuning/elapsed_s"}};
  return sources;
}

// a tuning's row of a comparison table (head, then its figures and its part); its best fitness
double tune_row(Study& st, Table& t, std::vector<std::string> head, const std::string& part) {
  const json& s = st.summary(part);
  head.push_back(num(s["tuning"]["best_fitness"].get<double>()));
  head.push_back(num(s["metrics"]["ec_mean_m"].get<double>()));
  head.push_back(num(s["metrics"]["ec_max_m"].get<double>()));
  head.push_back(num(s["tuning"]["elapsed_s"].get<double>()));
  head.push_back(part);
  t.rows.push_back(head);
  return s["tuning"]["best_fitness"].get<double>();
}

// PDC against TDC, tuned with the same budget
void compare_pdc_tdc(Study& st, Comparisons& cmp) {
  const int S = st.seeds;
  const std::vector<std::string>& contours = kContours;
  std::map<std::string, std::map<std::string, std::vector<double>>> by_controller;
  Table t;
  t.header = {"contour",   "controller", "seed",      "best_iae",
              "ec_mean_m", "ec_max_m",   "elapsed_s", "part"};
  for (const std::string& contour : contours)
    for (const char* c : {"pdc", "tdc"})
      for (int seed = 1; seed <= S; ++seed)
        by_controller[contour][c].push_back(tune_row(st, t, {contour, c, std::to_string(seed)},
                                                     tune_name(contour, "iae", "de", c, seed)));
  for (const std::string& contour : contours)
    cmp.compare("PDC vs TDC, " + contour, "best IAE [m s]", "PDC", by_controller[contour]["pdc"],
                "TDC", by_controller[contour]["tdc"]);
  st.table("compare_pdc_tdc", "PDC-PID against TDC-PID at the same budget",
           "the paper's DE on each controller's 18 gains under IAE, " + std::to_string(S) +
               " seeds each",
           st.command(tune_name("linear", "iae", "de", "tdc", 1)), t,
           {{"part_column", "part"}, {"sources", sources_for(run_sources())}});
}

// DE against PSO, GA and the stronger tuners at equal budget
void compare_tuners(Study& st, Comparisons& cmp, Evidence& ev) {
  const int S = st.seeds;
  auto& by_tuner = ev.by_tuner;
  Table t;
  t.header = {"algorithm", "seed", "best_iae", "ec_mean_m", "ec_max_m", "elapsed_s", "part"};
  Table band;
  for (const std::string& a : paper_compared_tuners()) {
    std::vector<std::string> ps;
    for (int seed = 1; seed <= S; ++seed) {
      ps.push_back(tune_name("linear", "iae", a, "pdc", seed));
      by_tuner[a].push_back(tune_row(st, t, {a, std::to_string(seed)}, ps.back()));
    }
    band = history_band(st, ps, "algorithm", a, "best", band);
    if (a != "de")
      cmp.compare("DE vs " + a + ", linear", "best IAE [m s]", "de", by_tuner["de"], a,
                  by_tuner[a]);
  }
  st.table("compare_tuners", "Tuners at equal budget (paper-linear, IAE, PDC)",
           "every tuner spends NP x (generations + 1) evaluations; elapsed_s on one core while "
           "another part ran on the other",
           st.command(tune_name("linear", "iae", "pagmo-pso", "pdc", 1)), t,
           {{"part_column", "part"}, {"sources", sources_for(run_sources())}});
  st.figure("fig_tuners", "Convergence of the compared tuners",
            "best IAE so far against evaluations, median and min-max band over the seeds",
            st.command(tune_name("linear", "iae", "lshade", "pdc", 1)), band,
            {{"type", "band"},
             {"x", "evaluations"},
             {"y", {"median"}},
             {"band", {"lo", "hi"}},
             {"group", "algorithm"},
             {"log_y", true}});
}

// the paper's law without gravity feed-forward
void compare_gravity(Study& st, Comparisons& cmp) {
  const int S = st.seeds;
  Table t;
  t.header = {"gravity_feedforward", "seed", "best_iae", "ec_mean_m", "ec_max_m",
              "elapsed_s",           "part"};
  std::vector<double> with, without;
  for (int seed = 1; seed <= S; ++seed) {
    with.push_back(tune_row(st, t, {"true", std::to_string(seed)},
                            tune_name("linear", "iae", "de", "pdc", seed)));
    without.push_back(tune_row(st, t, {"false", std::to_string(seed)},
                               tune_name("linear", "iae", "de", "pdc", seed, "-nogff")));
  }
  cmp.compare("gravity feed-forward, linear", "best IAE [m s]", "with", with, "without", without);
  st.table("compare_gravity", "PDC-PID with and without gravity feed-forward",
           "the paper's law (without) next to urtrace's default (with), both tuned by DE under "
           "IAE at the same budget",
           st.command(tune_name("linear", "iae", "de", "pdc", 1, "-nogff")), t,
           {{"part_column", "part"}, {"sources", sources_for(run_sources())}});
}

// DE against traditional tuning: Ziegler-Nichols and the hand gains (trial and error)
void compare_traditional(Study& st, Comparisons& cmp, Evidence& ev) {
  const int S = st.seeds;
  const std::vector<std::string>& contours = kContours;
  auto& zn_iae = ev.zn_iae;
  auto& hand_iae = ev.hand_iae;
  auto& cells = ev.cells;
  Table t;
  t.header = {"contour", "method", "seed", "iae", "ec_mean_m", "ec_max_m", "part"};
  const auto row = [&](const std::string& contour, const std::string& method,
                       const std::string& seed, const std::string& part) {
    const json& m = st.summary(part)["metrics"];
    t.rows.push_back({contour, method, seed, num(m["iae"].get<double>()),
                      num(m["ec_mean_m"].get<double>()), num(m["ec_max_m"].get<double>()), part});
    return m["iae"].get<double>();
  };
  for (const std::string& contour : contours) {
    for (int seed = 1; seed <= S; ++seed)
      row(contour, "DE", std::to_string(seed), tune_name(contour, "iae", "de", "pdc", seed));
    zn_iae[contour] = row(contour, "Ziegler-Nichols", "", "track-" + contour + "-zn");
    hand_iae[contour] = row(contour, "hand (trial and error)", "", "track-" + contour + "-hand");
    cmp.compare("DE vs Ziegler-Nichols, " + contour, "IAE [m s]", "DE", cells[contour]["iae"].iae,
                "Ziegler-Nichols", {zn_iae[contour]});
    cmp.compare("DE vs hand gains, " + contour, "IAE [m s]", "DE", cells[contour]["iae"].iae,
                "hand", {hand_iae[contour]});
  }
  st.table("compare_traditional", "DE against traditional tuning",
           "PDC-PID's IAE with DE's gains (per seed), closed-loop Ziegler-Nichols per joint "
           "(parts/zn/summary.json) and the hand gains",
           st.command("track-linear-zn"), t,
           {{"part_column", "part"},
            {"sources", sources_for({{"iae", "/metrics/iae"},
                                     {"ec_mean_m", "/metrics/ec_mean_m"},
                                     {"ec_max_m", "/metrics/ec_max_m"}})}});
}

// smoothness over random planar scenes
void apf_scenes(Study& st, Evidence& ev) {
  const PaperBudget& b = st.budget;
  auto& energy_diff = ev.energy_diff;
  bool& de_scenes_ok = ev.de_scenes_ok;
  Table t;
  t.header = {"scene",
              "intensities",
              "reached",
              "collision_free",
              "path_length_m",
              "turning_rad",
              "bending_energy_rad2_per_m",
              "part"};
  for (int k = 1; k <= b.random_scenes; ++k) {
    double e[2] = {0, 0};
    int i = 0;
    for (const char* which : {"table7", "de"}) {
      const std::string part = "apf-scene" + std::to_string(k) + "-" + which;
      const json& s = st.summary(part);
      const json& x = st.record(part)["extra"];
      const bool ok = x["reached"].get<bool>() && x["collision_free"].get<bool>();
      e[i++] = ok ? x["bending_energy_rad2_per_m"].get<double>() : INFINITY;
      if (std::string(which) == "de" && !ok) de_scenes_ok = false;
      t.rows.push_back({std::to_string(k), which, x["reached"].get<bool>() ? "true" : "false",
                        x["collision_free"].get<bool>() ? "true" : "false",
                        num(s["path_length_m"].get<double>()), num(s["turning_rad"].get<double>()),
                        num(x["bending_energy_rad2_per_m"].get<double>()), part});
    }
    energy_diff.push_back(e[1] - e[0]);
  }
  st.table("apf_scenes", "APF smoothness over random planar scenes",
           "paper-apf's start and goal with one random circular obstacle near the line; Table "
           "7's intensities against DE-tuned ones; bending energy = sum of turning^2 / step "
           "(not part of the fitness DE minimised)",
           st.command("apf-scene1-de"), t,
           {{"part_column", "part"},
            {"sources", sources_for({{"path_length_m", "/path_length_m"},
                                     {"turning_rad", "/turning_rad"},
                                     {"bending_energy_rad2_per_m",
                                      "part.json:/extra/bending_energy_rad2_per_m"}})}});
}

// the parts of the study, and where its CPU time went
void part_tables(Study& st, const std::vector<json>& parts, const StudyTiming& timing) {
  Table pt;
  pt.header = {"name", "kind", "dir", "seconds", "cpu_s", "rollout_steps", "command"};
  for (const json& p : parts)
    pt.rows.push_back({p["name"], p["kind"], p["dir"], num(p["seconds"].get<double>()),
                       num(p.value("cpu_s", 0.0)), num(p.value("rollout_steps", 0.0)),
                       p["command"]});
  st.table("parts", "Every part of the study",
           "its run directory, its time and the command that "
           "reproduces it",
           "urtrace paper --out DIR", pt);

  // where the CPU went: each kind of part's CPU time against a bare mj_step per simulated step
  Table kt;
  kt.header = {"kind", "parts", "cpu_s", "rollout_steps", "cpu_ratio"};
  {
    std::map<std::string, std::array<double, 3>> by_kind;  // parts, cpu_s, steps
    for (const json& p : parts) {
      auto& k = by_kind[p["kind"].get<std::string>()];
      k[0] += 1, k[1] += p.value("cpu_s", 0.0), k[2] += p.value("rollout_steps", 0.0);
    }
    for (const auto& [kind, k] : by_kind)
      kt.rows.push_back({kind, num(k[0]), num(k[1]), num(k[2]),
                         k[2] > 0 ? num(k[1] / (k[2] * timing.bare_step_s)) : ""});
  }
  st.table("timing-by-kind", "Where the study's CPU time went",
           "each kind of part's CPU time (its thread's) and simulated steps; cpu_ratio is its CPU "
           "per simulated step against a bare mj_step",
           "urtrace paper --out DIR", kt);
}

}  // namespace

json write_study(const fs::path& root, const PaperRequest& request, const PaperBudget& b,
                 const std::vector<json>& parts, const StudyTiming& timing) {
  Study st;
  st.root = root;
  st.parts = &parts;
  st.seeds = request.seeds;
  st.budget = b;
  ensure_directory(root / "tables");
  ensure_directory(root / "figures");
  const int S = request.seeds;
  const double alpha = 0.05;
  // the smallest difference a user would act on: 5 % of the better arm's median
  const double min_effect = 0.05;
  Evidence ev;
  gain_tables(st, ev);
  convergence_figures(st);
  contour_figures(st, ev);
  step_results(st, ev);
  apf_results(st);
  obstacle_cases(st, ev);
  Comparisons cmp;
  compare_pdc_tdc(st, cmp);
  compare_tuners(st, cmp, ev);
  compare_gravity(st, cmp);
  compare_traditional(st, cmp, ev);
  apf_scenes(st, ev);
  st.table("comparisons", "Comparisons over the seeds",
           "medians with exact percentile-bootstrap 95 % intervals; two-sided rank tests, "
           "uncorrected (the claims below are Holm-corrected over the claims)",
           "urtrace paper --out DIR", cmp.table);
  const json claims_json = write_claims(st, ev, alpha, min_effect);
  const json devs = deviations();
  Table dt;
  dt.header = {"topic", "paper", "urtrace", "consequence"};
  for (const json& d : devs)
    dt.rows.push_back({d["topic"], d["paper"], d["urtrace"], d["consequence"]});
  st.table("deviations", "Where urtrace departs from the paper", "and what follows from it",
           "urtrace paper --out DIR", dt);
  part_tables(st, parts, timing);

  const double floor_s = timing.floor_s;
  json study = {
      {"kind", to_string(RunKind::Study)},
      {"urtrace_version", URTRACE_VERSION},
      {"settings",
       {{"seeds", S},
        {"quick", request.quick},
        {"cores", timing.cores},
        {"budgets",
         {{"np", b.np},
          {"generations", b.generations},
          {"evaluations_per_tuning", b.np * (b.generations + 1)},
          {"apf_np", b.apf_np},
          {"apf_generations", b.apf_generations},
          {"random_scenes", b.random_scenes},
          {"step_duration_s", b.step_duration_s}}},
        {"compared_tuners", paper_compared_tuners()},
        {"alpha", alpha},
        {"min_effect_rel", min_effect},
        {"multiplicity",
         "each claim an intersection-union test of its own tests (its p the largest of "
         "theirs, none corrected inside it); Holm over the claims' p"},
        {"confidence", 0.95}}},
      {"environment", environment(timing.cores)},
      {"timing",
       {{"wall_s", timing.wall_s},
        {"floor_s", floor_s},
        {"ratio", floor_s > 0 ? timing.wall_s / floor_s : 0.0},
        {"rollout_steps", timing.rollout_steps},
        {"bare_step_s", timing.bare_step_s},
        {"bare_step_min_s", timing.bare_step_min_s},
        {"bare_step_max_s", timing.bare_step_max_s},
        {"bare_step_probes", timing.bare_step_probes},
        {"bare_step_alone_s", timing.bare_step_alone_s},
        {"cpu_s", timing.cpu_s},
        {"cpu_utilisation", timing.core_seconds > 0 ? timing.cpu_s / timing.core_seconds : 0.0},
        {"cpu_ratio", timing.bare_cpu_s > 0 ? timing.cpu_s / timing.bare_cpu_s : 0.0},
        {"cores", timing.cores},
        {"runs", timing.runs},
        {"this_run_wall_s", timing.this_run_wall_s},
        {"parts_run", timing.parts_run},
        {"parts_skipped", timing.parts_skipped},
        {"floor_definition",
         "summed over the runs into this directory (study-runs.json; a resumed study is timed "
         "whole): rollout_steps (mj_step calls of the runs' rollouts) x bare_step_s (one bare "
         "mj_step replaying a rollout's torques, in thread CPU time: the median of 5 probes of "
         "2 400 steps at the start and one of 1 000 before every part, on the part's thread "
         "while the others run, each after 100 untimed steps on data the thread keeps; "
         "bare_step_alone_s is the start's alone) / cores; cpu_utilisation = cpu_s / (wall_s x "
         "cores), below 1 where "
         "the "
         "parts waited or other processes held the cores; cpu_ratio = cpu_s / (rollout_steps x "
         "bare_step_s), the study's CPU per simulated step against a bare mj_step; parts_run and "
         "parts_skipped are this run's"}}},
      {"parts", parts},
      {"tables", st.tables},
      {"figures", st.figures},
      {"claims", claims_json},
      {"deviations", devs}};
  write_file_atomic(root / "study.json", study.dump(2) + "\n");
  return study;
}
}  // namespace urtrace::paper
