#include <sstream>

#include "../io/toml_reader.hpp"
#include "scenario_tables.hpp"
#include "urtrace/scenario/scenario.hpp"

namespace urtrace {

Gains read_gains(const TomlReader& r, const toml::table& t, const std::string& ctx) {
  r.only_keys(t, ctx, {"kp", "kd", "ki", "controller"});
  if (const auto c = r.string(t, "controller", ctx)) try {
      (void)parse_controller_kind(*c);
    } catch (const Error&) {
      r.fail(t.get("controller"), ctx + ".controller must be one of " + controller_kind_names() +
                                      ", got \"" + *c + "\"");
    }
  Gains g;
  const char* names[3] = {"kp", "kd", "ki"};
  Joints* dst[3] = {&g.kp, &g.kd, &g.ki};
  for (int i = 0; i < 3; ++i) {
    const auto v = r.joints(t, names[i], ctx);
    if (!v) r.fail(&t, ctx + " needs " + names[i] + " (six values, one per joint)");
    for (int j = 0; j < 6; ++j)
      if ((*v)[j] < 0)
        r.fail(t.get(names[i]), ctx + "." + names[i] + "[" + std::to_string(j + 1) +
                                    "] must not be negative, got " + format_number((*v)[j]));
    *dst[i] = *v;
  }
  return g;
}

Gains load_gains_file(const std::string& path) {
  const TomlReader r(path);
  const toml::table doc = r.parse(read_file(path));
  return read_gains(r, doc, path);
}

Gains load_gains_file(const std::string& path, ControllerKind controller) {
  const TomlReader r(path);
  const toml::table doc = r.parse(read_file(path));
  Gains g = read_gains(r, doc, path);
  if (const auto c = r.string(doc, "controller", "gains file"))
    if (*c != to_string(controller))
      r.fail(doc.get("controller"),
             "controller: the gains are for " + *c + ", the run uses " + to_string(controller) +
                 " (PDC and TDC gains differ in meaning): choose --controller " + *c +
                 " or gains written for " + to_string(controller));
  return g;
}

std::string gains_to_toml(const Gains& g, ControllerKind kind) {
  std::ostringstream s;
  s.precision(17);
  s << "# gains written by urtrace; read with `urtrace track --gains FILE`\n";
  s << "controller = \"" << to_string(kind) << "\"\n";
  const char* names[3] = {"kp", "kd", "ki"};
  const Joints* src[3] = {&g.kp, &g.kd, &g.ki};
  for (int i = 0; i < 3; ++i) {
    s << names[i] << " = [";
    for (int j = 0; j < 6; ++j) s << (j ? ", " : "") << (*src[i])[j];
    s << "]\n";
  }
  return s.str();
}

}  // namespace urtrace
