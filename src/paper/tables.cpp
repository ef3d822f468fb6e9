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
       d("Figs. 14-15's cases", "PDC-PID, the APF alone, PDC-APF; one scene, no numbers",
         "PDC on the circle ignoring the sphere; the whole-arm APF from 90 deg before the sphere "
         "to 45 deg past it (the paper's scene: the circle's start to 135 deg); PDC tracking the "
         "contour bent by the DE-tuned contour-following field (lift); the sphere at 90 deg and "
         "at further places on the circle, the claims replicated over them",
         "deviations are compared over the APF's arc; clearances are the whole arm's capsules "
         "against the sphere; the field's tuning gives one path whatever the seed, so the "
         "placements, not seeds, replicate"),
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
         "ramps (every joint arriving together, the slowest at its speed limit) and true steps "
         "(`urtrace step --shape step`), cut to the amplitude the robot can take; Figs. 9-10 "
         "draw both",
         "a full-size true step saturates every joint's torque; a ramp's overshoot and settling "
         "are not a step's, and the true step's small amplitude is not the paper's; under PDC "
         "the true step does not settle (the master, at rest, floors the slaves' derivative)"),
       d("The master-speed floor",
         "the slaves' derivative relative to the master's speed "
         "(eq. 4), undefined where the master rests",
         "|q_m'| floored at 0.2 rad/s in q_s'/q_m'",
         "near rest PDC's derivative term is bounded; the floor is a choice of urtrace's, "
         "compared with 0.5 rad/s in compare_master_floor"),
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

// ---- the paper's printed values (its Tables 4-6, §3) -------------------------------------

// Tables 4-5: diag{a, b, c} per gain, contour and fitness; "10.000" and "10,000" read as 10 000
struct PaperGains {
  const char* contour;
  const char* fitness;
  const char* kp;
  const char* kd;
  const char* ki;
};
constexpr PaperGains kPaperGains[] = {
    {"linear", "ise", "100, 4785, 155", "90, 10000, 375", "90, 10000, 96"},
    {"linear", "iae", "9766, 5676, 89", "8443, 10000, 1", "10000, 90, 10"},
    {"linear", "msdae", "5436, 90, 490", "5849, 7671, 221", "5673, 2351, 87"},
    {"circular", "ise", "9371, 6643, 9850", "10000, 1405, 2720", "4361, 183, 255"},
    {"circular", "iae", "90, 10000, 8805", "100, 1062, 1110", "6330, 750, 352"},
    {"circular", "msdae", "90, 8769, 9876", "4078, 1516, 2600", "1202, 127, 90"}};

// Table 6: e_c [m] (mean or max: undefined) and T_m1..T_m6 [N m]; the circle's ISE e_c printed
// as 2.32x10^6, read as 2.32x10^-6
struct PaperTorques {
  const char* contour;
  const char* fitness;
  double ec_m;
  double tau[6];
};
constexpr PaperTorques kPaperTable6[] = {
    {"linear", "ise", 3.72e-6, {0.94, 0.73, 0.63, 0.7, 0.9, 0.56}},
    {"linear", "iae", 8.18e-6, {0.56, 0.78, 0.78, 0.7, 0.5, 0.7}},
    {"linear", "msdae", 4.87e-6, {9.46, 0.73, 0.6, 0.67, 0.8, 0.5}},
    {"circular", "ise", 2.32e-6, {5.56, 1.43, 0.79, 1.3, 5.4, 0.7}},
    {"circular", "iae", 3.23e-6, {5.53, 1.74, 1.33, 1.6, 4.5, 0.9}},
    {"circular", "msdae", 1.29e-6, {5.43, 1.30, 0.84, 1.0, 0.37, 1.6}}};

const PaperGains& paper_gains(const std::string& contour, const std::string& fitness) {
  for (const PaperGains& g : kPaperGains)
    if (contour == g.contour && fitness == g.fitness) return g;
  throw Error(ErrorKind::Internal, "paper study: no printed gains for " + contour + " " + fitness);
}

const PaperTorques& paper_torques(const std::string& contour, const std::string& fitness) {
  for (const PaperTorques& t : kPaperTable6)
    if (contour == t.contour && fitness == t.fitness) return t;
  throw Error(ErrorKind::Internal, "paper study: no printed Table 6 row for " + contour);
}

// ---- tables and figures ----------------------------------------------------------------

// the joints of gain `g` in a tuning's summary within 5 % of its box's width of a bound:
// "2 upper, 5 lower"
std::string gains_at_bound(const json& s, const std::string& g) {
  std::string out;
  // at(): a part's summary without a field is an error that names it, not undefined behaviour
  const json& box = s.at("tuning").at("bounds");
  for (std::size_t j = 0; j < 6; ++j) {
    const double v = s.at("gains").at(g).at(j).get<double>(),
                 lo = box.at("lower").at(g).at(j).get<double>(),
                 hi = box.at("upper").at(g).at(j).get<double>(), margin = 0.05 * (hi - lo);
    const char* side = v >= hi - margin ? "upper" : v <= lo + margin ? "lower" : nullptr;
    if (side) out += (out.empty() ? "" : ", ") + std::to_string(j + 1) + " " + side;
  }
  return out;
}

json joint_labels(const std::string& stem, int first_column = 1) {
  json l = json::object();
  for (int j = 1; j <= 6; ++j)
    l[stem + std::to_string(j)] = "joint " + std::to_string(j + first_column - 1);
  return l;
}

// Tables 4-5 and 6: the DE-tuned PDC-PID gains, contour errors and mean torques per seed, beside
// the paper's printed values, and the paper's own law (no gravity feed-forward, linear IAE)
void gain_tables(Study& st, Evidence& ev) {
  const int S = st.seeds;
  const std::vector<std::string>& contours = kContours;
  const std::vector<std::string>& fitnesses = kFitnesses;
  auto& cells = ev.cells;
  const char* const kGains[] = {"kp", "kd", "ki"};
  // the seeds' tunings of a cell, with the paper's law's beside linear IAE
  const auto tunings = [&](const std::string& contour, const std::string& f) {
    std::vector<std::pair<std::string, std::string>> out;  // source label, part
    for (int seed = 1; seed <= S; ++seed)
      out.emplace_back("seed " + std::to_string(seed), tune_name(contour, f, "de", "pdc", seed));
    if (contour == "linear" && f == "iae")
      for (int seed = 1; seed <= S; ++seed)
        out.emplace_back("seed " + std::to_string(seed) + ", no gravity feed-forward",
                         tune_name(contour, f, "de", "pdc", seed, "-nogff"));
    return out;
  };
  for (const std::string& contour : contours) {
    Table t;
    t.header = {"fitness", "gain", "source", "paper_diag"};
    for (int j = 1; j <= 6; ++j) t.header.push_back("joint_" + std::to_string(j));
    t.header.insert(t.header.end(), {"best_fitness", "at_bound", "part"});
    json sources = {{"best_fitness", "/tuning/best_fitness"}};
    for (int j = 0; j < 6; ++j)
      sources["joint_" + std::to_string(j + 1)] = "/gains/{gain}/" + std::to_string(j);
    for (const std::string& f : fitnesses)
      for (const char* g : kGains) {
        const PaperGains& pg = paper_gains(contour, f);
        const std::string printed = std::string(g) == "kp" ? pg.kp : g[1] == 'd' ? pg.kd : pg.ki;
        std::vector<std::string> paper_row{upper(f), g, "paper", printed};
        paper_row.resize(t.header.size());
        t.rows.push_back(paper_row);
        for (const auto& [source, part] : tunings(contour, f)) {
          const json& s = st.summary(part);
          std::vector<std::string> row{upper(f), g, source, ""};
          for (int j = 0; j < 6; ++j) row.push_back(num(s.at("gains").at(g).at(j).get<double>()));
          row.push_back(num(s.at("tuning").at("best_fitness").get<double>()));
          row.push_back(gains_at_bound(s, g));
          row.push_back(part);
          t.rows.push_back(row);
        }
      }
    json labels = joint_labels("joint_");
    labels.update({{"fitness", "fitness"},
                   {"gain", "gain"},
                   {"source", "source"},
                   {"paper_diag", "the paper's diag{...}"},
                   {"best_fitness", "best fitness (ISE m² s, IAE m s, MSDAE m)"},
                   {"at_bound", "joints within 5 % of a bound of the box"},
                   {"part", "part"}});
    const bool linear = contour == "linear";
    st.table(
        linear ? "table4" : "table5",
        std::string("Table ") + (linear ? "4" : "5") + ": DE-tuned PDC-PID gains, " +
            (linear ? "linear" : "non-linear (circular)") + " contour",
        "Per fitness and gain: the paper's printed diag{...} (three entries for a six-joint arm: "
        "which joints they are is not said) and urtrace's six joints, one row per seed" +
            std::string(linear ? "; under IAE also the paper's own law (no gravity "
                                 "feed-forward)"
                               : "") +
            ". Comparable: the order of magnitude and where a gain sits in its box (the paper "
            "says its DE found 'gains at the specified bounds'); not comparable entry by entry: "
            "the contour, the plant and the kd box differ (deviations). The last column flags "
            "gains within 5 % of the box's width of a bound, where the box may have held the "
            "tuner back.",
        st.command(tune_name(contour, "iae", "de", "pdc", 1)), t,
        {{"part_column", "part"}, {"sources", sources}, {"labels", labels}});
  }

  // Table 6: the paper's row, each seed's, their median; linear IAE also without feed-forward
  Table t6;
  t6.header = {"contour", "fitness", "source", "ec_paper_m", "ec_mean_m", "ec_max_m"};
  for (int j = 1; j <= 6; ++j) t6.header.push_back("tau_mean_abs_Nm_j" + std::to_string(j));
  t6.header.push_back("part");
  Table& fig8 = ev.fig8;
  fig8.header = {"contour", "case", "joint", "tau_mean_abs_Nm"};
  for (const std::string& contour : contours)
    for (const std::string& f : fitnesses) {
      const PaperTorques& pt = paper_torques(contour, f);
      std::vector<std::string> paper_row{contour, upper(f), "paper", num(pt.ec_m), "", ""};
      for (double v : pt.tau) paper_row.push_back(num(v));
      paper_row.push_back("");
      t6.rows.push_back(paper_row);
      GainCell& c = cells[contour][f];
      std::map<std::string, std::vector<Joints>> tau_of;  // "" or the no-feed-forward label
      std::map<std::string, std::vector<double>> ec_mean_of, ec_max_of;
      for (const auto& [source, part] : tunings(contour, f)) {
        const json& s = st.summary(part);
        const json& m = s.at("metrics");
        Joints tau;
        for (int j = 0; j < 6; ++j) tau[j] = m.at("tau_mean_abs_Nm").at(j).get<double>();
        const bool own = source.find("feed-forward") == std::string::npos;
        if (own) {
          c.best.push_back(s["tuning"]["best_fitness"].get<double>());
          c.ec_mean.push_back(m["ec_mean_m"].get<double>());
          c.ec_max.push_back(m["ec_max_m"].get<double>());
          c.iae.push_back(m["iae"].get<double>());
          c.tau.push_back(tau);
          c.tau_sum.push_back(tau.sum());
        }
        const std::string key = own ? "" : ", no gravity feed-forward";
        tau_of[key].push_back(tau);
        ec_mean_of[key].push_back(m["ec_mean_m"].get<double>());
        ec_max_of[key].push_back(m["ec_max_m"].get<double>());
        std::vector<std::string> r{contour,
                                   upper(f),
                                   source,
                                   "",
                                   num(m["ec_mean_m"].get<double>()),
                                   num(m["ec_max_m"].get<double>())};
        for (int j = 0; j < 6; ++j) r.push_back(num(tau[j]));
        r.push_back(part);
        t6.rows.push_back(r);
      }
      for (const auto& [key, taus] : tau_of) {
        std::vector<std::string> r{contour,
                                   upper(f),
                                   "median of " + std::to_string(taus.size()) + " seeds" + key,
                                   "",
                                   num(median(ec_mean_of[key])),
                                   num(median(ec_max_of[key]))};
        for (int j = 0; j < 6; ++j) {
          std::vector<double> v;
          for (const Joints& t : taus) v.push_back(t[j]);
          r.push_back(num(median(v)));
          if (key.empty())
            fig8.rows.push_back(
                {contour, upper(f) + " urtrace (median)", std::to_string(j + 1), num(median(v))});
        }
        r.push_back("");
        t6.rows.push_back(r);
      }
      for (int j = 0; j < 6; ++j)
        fig8.rows.push_back({contour, upper(f) + " paper", std::to_string(j + 1), num(pt.tau[j])});
    }
  json t6_sources = {{"ec_mean_m", "/metrics/ec_mean_m"}, {"ec_max_m", "/metrics/ec_max_m"}};
  json t6_labels = {{"contour", "contour"},    {"fitness", "fitness"},
                    {"source", "source"},      {"ec_paper_m", "the paper's e_c"},
                    {"ec_mean_m", "mean e_c"}, {"ec_max_m", "max e_c"},
                    {"part", "part"}};
  for (int j = 0; j < 6; ++j) {
    t6_sources["tau_mean_abs_Nm_j" + std::to_string(j + 1)] =
        "/metrics/tau_mean_abs_Nm/" + std::to_string(j);
    t6_labels["tau_mean_abs_Nm_j" + std::to_string(j + 1)] =
        "mean |τ| joint " + std::to_string(j + 1);
  }
  st.table("table6", "Table 6: contour error and mean torque per joint",
           "Per contour and fitness: the paper's printed row, urtrace's per seed (the DE-tuned "
           "gains' rollout) and their median; on the line under IAE also the paper's own law "
           "without gravity feed-forward. e_c is the exact distance of the flange from the "
           "contour, its mean and its max over the run (the paper's one e_c is either). "
           "Comparable: which fitness gives the least e_c and torque on each contour. Not "
           "comparable: the torques of joints 2-3 (urtrace's carry the arm's gravity, 14-16 N m; "
           "the paper's 0.6-1.7 N m cannot, so they exclude it or are another arm's) and of "
           "joints 1, 5, 6 (urtrace's plant has no friction); the errors' absolute size (another "
           "contour and plant).",
           st.command(tune_name("linear", "ise", "de", "pdc", 1)), t6,
           {{"part_column", "part"}, {"sources", t6_sources}, {"labels", t6_labels}});
}

// a band figure's spec: the median of `x` per `group` with its min-max band, on a log scale;
// with `facet_labels`, each group on its own axis titled by its label
json band_spec(const std::string& x, const std::string& group, const json& facet_labels = {}) {
  json spec = {{"type", "band"},       {"x", x},         {"y", {"median"}},
               {"band", {"lo", "hi"}}, {"group", group}, {"log_y", true}};
  if (!facet_labels.is_null()) spec["facet"] = group, spec["facet_labels"] = facet_labels;
  return spec;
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
    st.figure(
        linear ? "fig3" : "fig4",
        std::string("Fig. ") + (linear ? "3" : "4") + ": DE convergence, " + contour,
        "best fitness so far against evaluations: median over " + std::to_string(S) +
            " seeds with the min-max band, each fitness on its own axis in its own unit",
        st.command(tune_name(contour, "iae", "de", "pdc", 1)), band,
        band_spec(
            "evaluations", "fitness",
            {{"ISE", "best ISE [m² s]"}, {"IAE", "best IAE [m s]"}, {"MSDAE", "best MSDAE [m]"}}));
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
    std::map<std::string, Table> paths, along;  // Figs. 6-7, after Fig. 5 (the paper's order)
    for (const std::string& contour : contours) {
      Table& path = paths[contour];
      path.header = {"case", "x_m", "y_m", "z_m"};
      along[contour].header = {"case", "s_m", "ec_m"};
      for (const std::string& f : fitnesses) {
        const std::string part = tune_name(contour, f, "de", "pdc", 1);
        const Table log = read_csv(root / "parts" / part / "log.csv", 10);
        const int t = log.column("t_s"), ec = log.column("ec_m"), x = log.column("x_m"),
                  xd = log.column("xd_m");
        // the error against the desired point's arc length along the contour
        double s_m = 0;
        for (std::size_t i = 0; i < log.rows.size(); ++i) {
          const auto& r = log.rows[i];
          fig5.rows.push_back({contour + " " + upper(f), r[t], r[ec]});
          path.rows.push_back({upper(f), r[x], r[x + 1], r[x + 2]});
          if (i > 0) {
            const auto& q = log.rows[i - 1];
            double d2 = 0;
            for (int k = 0; k < 3; ++k) {
              const double d = to_double(r[xd + k]) - to_double(q[xd + k]);
              d2 += d * d;
            }
            s_m += std::sqrt(d2);
          }
          along[contour].rows.push_back({upper(f), num(s_m), r[ec]});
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
                "errors are micrometres, so the curves overlap at this scale: the figure below "
                "draws the error along the path",
                st.command(tune_name(contour, "ise", "de", "pdc", 1)), path,
                {{"type", "path3d"}, {"x", "x_m"}, {"y", "y_m"}, {"z", "z_m"}, {"group", "case"}});
      st.figure(linear ? "fig6_error" : "fig7_error",
                std::string("Fig. ") + (linear ? "6" : "7") +
                    ", magnified: the contour error "
                    "along the " +
                    contour + " contour",
                "e_c of the DE-tuned gains of seed 1 against the desired point's arc length along "
                "the contour (the 3D view above at micrometre scale)",
                st.command(tune_name(contour, "ise", "de", "pdc", 1)), along[contour],
                {{"type", "lines"},
                 {"x", "s_m"},
                 {"y", {"ec_m"}},
                 {"group", "case"},
                 {"x_label", "arc length along the contour [m]"},
                 {"y_words", "contour error e_c"}});
    }
    st.figure("fig8", "Fig. 8: mean torques",
              "mean |tau| per joint, urtrace's median over the seeds beside the paper's Table 6, "
              "per fitness, one panel per contour (urtrace's joints 2-3 carry the arm's gravity, "
              "the paper's do not: see Table 6)",
              st.command(tune_name("linear", "iae", "de", "pdc", 1)), ev.fig8,
              {{"type", "bars"},
               {"x", "joint"},
               {"y", {"tau_mean_abs_Nm"}},
               {"group", "case"},
               {"facet", "contour"},
               {"facet_labels",
                {{"linear", "linear: mean |τ| [N·m]"}, {"circular", "circular: mean |τ| [N·m]"}}}});
  }
}

// Figs. 9-10 and the overshoot claim's figures: the step responses
void step_results(Study& st, Evidence& ev) {
  const int S = st.seeds;
  const fs::path& root = st.root;
  const std::vector<std::string>& contours = kContours;
  Table steps;
  steps.header = {
      "part",  "target",        "shape",          "gains",           "controller",
      "joint", "overshoot_pct", "peak_error_rad", "settling_time_s", "residual_speed_rad_s"};
  // a step part's rows; the largest PDC overshoot, and PDC's rows still moving at the end
  const auto step_rows = [&](const std::string& part, const std::string& target,
                             const std::string& gains,
                             const std::vector<std::string>& controllers) {
    const json& s = st.summary(part);
    double worst = 0;
    for (const std::string& c : controllers)
      for (const json& j : s.at(c).at("joints")) {
        const double residual = j.at("residual_speed_rad_s").get<double>();
        steps.rows.push_back(
            {part, target, s.at("shape").get<std::string>(), gains, c,
             std::to_string(j["joint"].get<int>()), num(j["overshoot_pct"].get<double>()),
             num(j["peak_error_rad"].get<double>()),
             j["settling_time_s"].is_null() ? std::string()
                                            : num(j["settling_time_s"].get<double>()),
             num(residual)});
        if (c != "pdc") continue;
        worst = std::max(worst, j["overshoot_pct"].get<double>());
        ev.residual_max = std::max(ev.residual_max, residual);
        ++ev.pdc_step_rows;
        if (residual > kResidualSpeedLimit) ++ev.residual_rows;
      }
    return worst;
  };
  for (int config : {1, 2}) {
    const std::string c = std::to_string(config);
    ev.hand_overshoot =
        std::max(ev.hand_overshoot, step_rows("step-c" + c, "config " + c, "hand", {"pdc", "tdc"}));
    ev.true_overshoot = std::max(ev.true_overshoot, step_rows("step-c" + c + "-true", "config " + c,
                                                              "hand", {"pdc", "tdc"}));
  }
  for (int k = 1; k <= st.budget.step_targets; ++k)
    ev.target_overshoot.push_back(step_rows("step-target" + std::to_string(k),
                                            "target " + std::to_string(k), "hand", {"pdc", "tdc"}));
  for (int seed = 1; seed <= S; ++seed)
    for (int k = 0; k < 2; ++k)
      for (int config : {1, 2}) {
        const std::string part =
            seed_part("step-c" + std::to_string(config) + "-" + contours[k] + "-tuned", seed);
        ev.tuned_overshoot[k] = std::max(
            ev.tuned_overshoot[k], step_rows(part, "config " + std::to_string(config),
                                             "DE-tuned on " + contours[k] + " (IAE)", {"pdc"}));
      }
  json labels = {{"part", "part"},
                 {"target", "target"},
                 {"shape", "shape"},
                 {"gains", "gains"},
                 {"controller", "controller"},
                 {"joint", "joint"},
                 {"overshoot_pct", "overshoot"},
                 {"peak_error_rad", "peak tracking error"},
                 {"settling_time_s", "settling time (2 % band)"},
                 {"residual_speed_rad_s", "residual speed (last 0.2 s)"}};
  st.table("steps", "Step responses: overshoot, peak error, settling, residual motion",
           "From the upright pose to the paper's configurations 1 and 2, as ramps the robot can "
           "follow and as true steps (cut to the amplitude the robot can take), and as ramps to " +
               std::to_string(st.budget.step_targets) +
               " more targets; hand gains under PDC and TDC, and the PDC gains DE tuned (IAE) on "
               "each contour. A residual speed above 0.05 rad/s is a joint still moving at the "
               "end (a limit cycle or an unsettled step): the overshoot claim counts it.",
           st.command("step-c1"), steps, {{"part_column", "part"}, {"labels", labels}});
  for (int joint : {2, 3}) {
    Table fig;
    fig.header = {"shape", "case", "t_s", "error_rad"};
    for (const char* shape : {"", "-true"})
      for (int config : {1, 2})
        for (const char* c : {"pdc", "tdc"}) {
          const Table log = read_csv(root / "parts" / ("step-c" + std::to_string(config) + shape) /
                                         ("step_" + std::string(c) + ".csv"),
                                     5);
          const int t = log.column("t_s"), qd = log.column("qd" + std::to_string(joint) + "_rad"),
                    q = log.column("q" + std::to_string(joint) + "_rad");
          for (const auto& r : log.rows)
            fig.rows.push_back({*shape ? "true step" : "ramp",
                                "config " + std::to_string(config) + " " + upper(c), r[t],
                                num(to_double(r[qd]) - to_double(r[q]))});
        }
    const std::string j = std::to_string(joint);
    st.figure(joint == 2 ? "fig9" : "fig10",
              "Fig. " + std::string(joint == 2 ? "9" : "10") + ": tracking error of joint " + j +
                  " in its step responses",
              "the reference minus joint " + j +
                  "'s angle, configurations 1 and 2, hand gains, PDC against TDC: as ramps "
                  "(above) and as true steps (below), as the paper's 'dif.' curves",
              st.command("step-c1"), fig,
              {{"type", "lines"},
               {"x", "t_s"},
               {"y", {"error_rad"}},
               {"group", "case"},
               {"facet", "shape"},
               {"x_label", "time [s]"},
               {"facet_labels",
                {{"ramp", "ramp: q_ref - q" + j + " [rad]"},
                 {"true step", "true step: q_ref - q" + j + " [rad]"}}}});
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
              "median over the seeds with the min-max band; the best and the population's mean "
              "each on its own axis (the mean is orders of magnitude above the best)",
              st.command("apf-tune-s1"), fig11,
              band_spec("generation", "series",
                        {{"best", "best APF fitness (dimensionless)"},
                         {"mean", "mean APF fitness (dimensionless)"}}));
    Table fig12;
    fig12.header = {"case", "s", "x_m", "y_m", "z_m"};
    for (const auto& [name, part] : std::vector<std::pair<std::string, std::string>>{
             {"DE-tuned (seed 1)", "apf-tune-s1"}, {"Table 7", "apf-table7"}}) {
      const Table p = read_csv(root / "parts" / part / "path.csv");
      for (const auto& r : p.rows) fig12.rows.push_back({name, r[0], r[1], r[2], r[3]});
    }
    st.figure("fig12", "Fig. 12: the APF path and the obstacle",
              "the planar path with DE's intensities (seed 1) and with Table 7's, in paper-apf's "
              "plane z = 0.3 m, the obstacle the circle it cuts from it",
              st.command("apf-tune-s1"), fig12,
              {{"type", "path2d"},
               {"x", "x_m"},
               {"y", "y_m"},
               {"group", "case"},
               {"x_label", "x [m]"},
               {"y_label", "y [m]"},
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

// Figs. 14-15: the three cases on the circle with a sphere on it, in the paper's scene and with
// the sphere elsewhere on the circle
void obstacle_cases(Study& st, Evidence& ev) {
  const fs::path& root = st.root;
  Table cases;
  cases.header = {"placement_deg",        "case",
                  "min_clearance_m",      "deviation_max_m",
                  "deviation_mean_m",     "arc_deviation_max_m",
                  "arc_deviation_mean_m", "part"};
  const auto row = [&](int deg, const std::string& name, const std::string& part) {
    const json& e = st.record(part).at("extra");
    const json& d = e.at("deviation");
    cases.rows.push_back(
        {std::to_string(deg), name, num(e.at("clearance").at("min_clearance_m").get<double>()),
         num(d.at("deviation_max_m").get<double>()), num(d.at("deviation_mean_m").get<double>()),
         num(d.at("arc_deviation_max_m").get<double>()),
         num(d.at("arc_deviation_mean_m").get<double>()), part});
    return std::make_pair(e["clearance"]["min_clearance_m"].get<double>(),
                          d["arc_deviation_mean_m"].get<double>());
  };
  const int placements = std::min(st.budget.obstacle_placements, int(kPlacementsDeg.size()));
  for (int k = 0; k < placements; ++k) {
    const int deg = kPlacementsDeg[std::size_t(k)];
    const std::string x = placement_suffix(deg);
    ev.ignore_clearance.push_back(
        row(deg, "PDC-PID ignoring the obstacle", "pdc-ignore" + x).first);
    const auto apf = row(deg, "APF alone (whole arm)", "apf" + x);
    ev.apf_clearance.push_back(apf.first);
    ev.apf_arc_mean.push_back(apf.second);
    const auto pa = row(deg, "PDC-APF (DE-tuned field)", deg == 90 ? "pdc-apf-s1" : "pdc-apf" + x);
    ev.pdcapf_clearance.push_back(pa.first);
    ev.pdcapf_arc_mean.push_back(pa.second);
  }
  const std::string x = "part.json:/extra/";
  st.table(
      "fig14_15_cases", "Figs. 14-15: clearance and deviation of the three cases",
      "With the sphere where the paper's scene has it (90 deg on the circle) and at " +
          std::to_string(placements - 1) +
          " other places: the whole arm's minimum clearance to the sphere (capsules, every "
          "sample; below 0 it passes through) and the flange's deviation from the circle, "
          "over the whole path and over the APF's arc (90 deg before the sphere to 45 deg "
          "past it)",
      st.command("pdc-apf-s1"), cases,
      {{"part_column", "part"},
       {"labels",
        {{"placement_deg", "sphere at [deg]"},
         {"case", "case"},
         {"min_clearance_m", "whole-arm clearance"},
         {"deviation_max_m", "max deviation"},
         {"deviation_mean_m", "mean deviation"},
         {"arc_deviation_max_m", "max deviation over the arc"},
         {"arc_deviation_mean_m", "mean deviation over the arc"},
         {"part", "part"}}},
       {"sources", sources_for({{"min_clearance_m", x + "clearance/min_clearance_m"},
                                {"deviation_max_m", x + "deviation/deviation_max_m"},
                                {"deviation_mean_m", x + "deviation/deviation_mean_m"},
                                {"arc_deviation_max_m", x + "deviation/arc_deviation_max_m"},
                                {"arc_deviation_mean_m", x + "deviation/arc_deviation_mean_m"}})}});
  Table fig14;
  fig14.header = {"case", "x_m", "y_m", "z_m"};
  for (const auto& [name, part] : std::vector<std::pair<std::string, std::string>>{
           {"PDC-PID ignoring the obstacle", "pdc-ignore"}, {"PDC-APF", "pdc-apf-s1"}}) {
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
            "the arm's joint trajectories replayed in the paper's scene; the table under the "
            "view gives each case's whole-arm clearance and deviation at every placement",
            st.command("pdc-apf-s1"), cases,
            {{"type", "replay3d"},
             {"csv", "tables/fig14_15_cases.csv"},
             {"runs", {"parts/pdc-ignore", "parts/apf", "parts/pdc-apf-s1"}},
             {"labels", {"PDC-PID ignoring the obstacle", "APF alone", "PDC-APF"}},
             {"robot", "ur5"},
             {"obstacles_from", "parts/pdc-apf-plan-s1"}});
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
    if (xb.size() == 1 || xb.size() == xa.size()) {
      // against a deterministic method's value, or paired by seed: the arms of a seed share its
      // initial population, so their differences are tested, not two samples
      std::vector<double> d;
      for (std::size_t i = 0; i < xa.size(); ++i) d.push_back(xa[i] - xb[xb.size() == 1 ? 0 : i]);
      p = wilcoxon_signed_rank(d, Alternative::TwoSided).p;
      test = xb.size() == 1 ? "Wilcoxon signed-rank of a - b"
                            : "Wilcoxon signed-rank of a - b, paired by seed";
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
  json spec = band_spec("evaluations", "algorithm");
  spec["y_label"] = "best IAE [m s]";
  st.figure("fig_tuners", "Convergence of the compared tuners",
            "best IAE so far against evaluations, median and min-max band over the seeds",
            st.command(tune_name("linear", "iae", "lshade", "pdc", 1)), band, spec);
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

// PDC's master-speed floor: the scenarios' 0.2 rad/s against 0.5, each tuned at the same budget
void compare_master_floor(Study& st, Comparisons& cmp) {
  const int S = st.seeds;
  Table t;
  t.header = {"contour",   "floor_rad_s", "seed",      "best_iae",
              "ec_mean_m", "ec_max_m",    "elapsed_s", "part"};
  std::string verdict;
  for (const std::string& contour : kContours) {
    std::vector<double> low, high;
    for (int seed = 1; seed <= S; ++seed) {
      low.push_back(tune_row(st, t, {contour, "0.2", std::to_string(seed)},
                             tune_name(contour, "iae", "de", "pdc", seed)));
      high.push_back(tune_row(st, t, {contour, "0.5", std::to_string(seed)},
                              tune_name(contour, "iae", "de", "pdc", seed, "-floor05")));
    }
    cmp.compare("master-speed floor 0.2 vs 0.5, " + contour, "best IAE [m s]", "0.2", low, "0.5",
                high);
    int wins = 0;
    for (int i = 0; i < S; ++i) wins += low[std::size_t(i)] <= high[std::size_t(i)];
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "%s%s: median best IAE %.4g (0.2) against %.4g (0.5), 0.2 as "
                  "good or better in %d of %d seeds",
                  verdict.empty() ? "" : "; ", contour.c_str(), median(low), median(high), wins, S);
    verdict += buf;
  }
  st.table("compare_master_floor", "PDC's master-speed floor: 0.2 against 0.5 rad/s",
           "The slaves' derivative divides by the master's speed, floored near rest (eq. 4 is "
           "undefined there); the scenarios use 0.2 rad/s. Both floors tuned by DE under IAE at "
           "the same budget, per seed: " +
               verdict +
               ". The scenarios keep 0.2 unless 0.5 is "
               "better on both contours (the comparisons table gives the paired test).",
           st.command(tune_name("linear", "iae", "de", "pdc", 1, "-floor05")), t,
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
  compare_master_floor(st, cmp);
  compare_traditional(st, cmp, ev);
  apf_scenes(st, ev);
  st.table("comparisons", "Comparisons over the seeds",
           "medians with exact percentile-bootstrap 95 % intervals; two-sided rank tests, paired "
           "by seed where both arms have the seeds, uncorrected (the claims are Holm-corrected "
           "over the claims)",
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
  // where the CPU went beyond the rollouts' steps: the plans (no rollout steps), and the main
  // thread (the probes, the schedule, the tables); the rollout parts' own CPU per simulated step
  double rollout_cpu = 0, plan_cpu = 0, parts_cpu = 0;
  long long rollout_part_steps = 0;
  for (const json& p : parts) {
    const double c = p.value("cpu_s", 0.0);
    const long long n = p.value("rollout_steps", 0LL);
    parts_cpu += c;
    if (n > 0) rollout_cpu += c, rollout_part_steps += n;
    if (p.value("kind", "") == "plan") plan_cpu += c;
  }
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
        {"rollout_parts_cpu_ratio",
         rollout_part_steps > 0 && timing.bare_step_s > 0
             ? rollout_cpu / (double(rollout_part_steps) * timing.bare_step_s)
             : 0.0},
        {"plan_cpu_s", plan_cpu},
        {"outside_parts_cpu_s", std::max(0.0, timing.cpu_s - parts_cpu)},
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
         "bare_step_s), the study's CPU per simulated step against a bare mj_step; "
         "rollout_parts_cpu_ratio the same over the parts that step a rollout (their threads' "
         "CPU), without plan_cpu_s (the plans' CPU: no rollout steps) and outside_parts_cpu_s "
         "(the main thread: probes, schedule, tables); parts_run and parts_skipped are this "
         "run's"}}},
      {"parts", parts},
      {"tables", st.tables},
      {"figures", st.figures},
      {"claims", claims_json},
      {"deviations", devs}};
  write_file_atomic(root / "study.json", study.dump(2) + "\n");
  return study;
}
}  // namespace urtrace::paper
