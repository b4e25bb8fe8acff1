#include "model/io/plan_file.h"

#include "model/io/head_file.h"
#include "model/io/parse_number.h"

#include <cmath>
#include <map>
#include <set>
#include <sstream>

namespace avs::io {

const TolerancePlan* PlanFile::Find(const std::string& name) const {
  for (const TolerancePlan& p : plans)
    if (p.name == name) return &p;
  return nullptr;
}

namespace {

int DhIndexByName(const std::string& s) {
  for (int p = 0; p < 4; ++p)
    if (s == DhErrorName(p)) return p;
  return -1;
}

CostModel ReadCostModel(const YamlNode& n) {
  n.CheckKeys({"name", "type", "unit", "A", "k", "delta0", "g0", "a", "b", "delta_a", "delta_b"});
  CostModel m;
  m.name = n["name"].String();
  if (FindTable2CostModel(m.name)) n["name"].Fail("'" + m.name + "' is a built-in Table 2 model; choose another name");
  const std::string unit_name = n["unit"].String();
  const auto unit = ParseLengthUnit(unit_name);
  if (!unit) n["unit"].Fail("unknown length unit '" + Excerpt(unit_name) + "'");
  const double u = unit->millimetres;
  const std::string type = n["type"].String();
  if (type == "exponential") {
    m.kind = CostModel::Kind::kExponential;
    m.A = n["A"].Double();
    m.k = n["k"].Double() / u;  // 1/unit → 1/mm
    m.delta0 = n["delta0"].Double() * u;
    m.g0 = n["g0"].Double();
  } else if (type == "reciprocal" || type == "reciprocal_square") {
    m.kind = type == "reciprocal" ? CostModel::Kind::kReciprocal : CostModel::Kind::kReciprocalSquare;
    m.a = n["a"].Double();
    // b/δ with δ in the file's unit equals (b·u)/δ_mm (and b·u² for the square).
    m.b = n["b"].Double() * (type == "reciprocal" ? u : u * u);
  } else {
    n["type"].Fail("expected exponential, reciprocal or reciprocal_square, got '" + type + "'");
  }
  m.delta_a = n["delta_a"].Scaled(u, kMaxLengthMm, "mm", Sign::kPositive);
  m.delta_b = n["delta_b"].Scaled(u, kMaxLengthMm, "mm", Sign::kPositive);
  for (double v : {m.A, m.k, m.delta0, m.g0, m.a, m.b})
    if (!std::isfinite(v)) n.Fail("a coefficient is out of range once converted to mm");
  if (!(m.delta_a < m.delta_b)) n.Fail("delta_a must be below delta_b");
  return m;
}

// unit: the size of one file unit of this parameter (rad or mm), for `rough`.
void ReadFeatureSettings(const YamlNode& n, Feature* f, const TolerancePlan& plan, double unit, bool angular) {
  n.CheckKeys({"cost_model", "manufacturing", "free", "tie", "rough"});
  if (auto c = n.Optional("cost_model")) {
    f->cost_model = c->String() == "none" ? "" : c->String();
    if (!f->cost_model.empty() && !plan.FindCostModel(f->cost_model))
      c->Fail("unknown cost model '" + f->cost_model + "' (built-in: ext_rotational_surface, hole, plane, "
              "location, average; or one under cost_models)");
  }
  if (auto m = n.Optional("manufacturing")) f->manufacturing = m->Bool();
  if (auto fr = n.Optional("free")) f->free = fr->Bool();
  if (auto t = n.Optional("tie")) f->tie = t->String();
  if (auto r = n.Optional("rough")) {
    f->rough_tolerance = r->Scaled(unit, angular ? kMaxAngleToleranceRad : kMaxLengthMm, angular ? "rad" : "mm", Sign::kPositive);
  }
}

}  // namespace

PlanFile ParsePlanFile(const YamlNode& root, const Head& head) {
  root.CheckKeys({"units", "description", "cost", "cost_models", "features", "parts", "plans"});
  PlanFile out;
  out.path = root.file();
  out.units = ReadUnits(root);
  const double lu = out.units.length.millimetres, au = out.units.angle.radians;

  TolerancePlan proto;  // settings shared by every plan
  proto.cost_models = Table2CostModels();
  if (auto cm = root.Optional("cost_models")) {
    for (const YamlNode& n : cm->Sequence()) {
      CostModel m = ReadCostModel(n);
      if (proto.FindCostModel(m.name)) n["name"].Fail("duplicate cost model '" + m.name + "'");
      proto.cost_models.push_back(m);
    }
  }
  if (auto c = root.Optional("cost")) {
    c->CheckKeys({"angle_reference_length_mm", "angular_cost_factor"});
    // Each may be left out: the defaults are the paper's (1 mm, factor 1.5; model/cost_tolerance.h).
    if (auto v = c->Optional("angle_reference_length_mm"))
      proto.conversion.angle_reference_length_mm = v->Scaled(1, kMaxLengthMm, "mm", Sign::kPositive);
    if (auto v = c->Optional("angular_cost_factor"))
      proto.conversion.angular_cost_factor = v->Scaled(1, 1e6, "(a factor)", Sign::kPositive);
  }
  // Feature defaults: every parameter must say how it is priced.
  std::array<Feature, 4> defaults;
  const YamlNode features = root["features"];
  features.CheckKeys({"dtheta", "dd", "dr", "dalpha"});
  for (int p = 0; p < 4; ++p) {
    const YamlNode f = features[DhErrorName(p)];
    if (!f.Has("cost_model") || !f.Has("manufacturing"))
      f.Fail("each feature needs cost_model (a model name or none) and manufacturing (true/false)");
    ReadFeatureSettings(f, &defaults[p], proto, DhIsAngular(p) ? au : lu, DhIsAngular(p));
  }
  // Parts.
  std::vector<PlanPart> parts;
  std::map<std::string, int> part_index;
  std::vector<int> owner(head.num_links(), -1);
  for (const YamlNode& pn : root["parts"].Sequence()) {
    pn.CheckKeys({"name", "links", "quantity"});
    PlanPart part;
    part.name = pn["name"].String();
    if (part_index.count(part.name)) pn["name"].Fail("duplicate part '" + part.name + "'");
    for (const YamlNode& ln : pn["links"].Sequence()) {
      const int l = head.FindLink(ln.String());
      if (l < 0) ln.Fail("unknown link '" + ln.String() + "' (head '" + head.name() + "')");
      // The part being read is not in `parts` yet (fuzz_optimize_plan: indexing it read past the end).
      if (owner[l] == static_cast<int>(parts.size())) ln.Fail("link '" + ln.String() + "' is listed twice in this part");
      if (owner[l] >= 0) ln.Fail("link '" + ln.String() + "' already belongs to part '" + parts[owner[l]].name + "'");
      owner[l] = static_cast<int>(parts.size());
      part.links.push_back(l);
    }
    if (part.links.empty()) pn["links"].Fail("a part needs at least one link");
    if (auto q = pn.Optional("quantity")) {
      part.quantity = q->Int(1, 1000000);
    }
    part.features = defaults;
    part_index[part.name] = static_cast<int>(parts.size());
    parts.push_back(part);
  }
  for (int l = 0; l < head.num_links(); ++l)
    if (owner[l] < 0) root["parts"].Fail("link '" + head.links()[l].name + "' belongs to no part");

  std::set<std::string> names;
  for (const YamlNode& pn : root["plans"].Sequence()) {
    pn.CheckKeys({"name", "description", "tolerances", "features"});
    TolerancePlan plan = proto;
    plan.name = pn["name"].String();
    if (!names.insert(plan.name).second) pn["name"].Fail("duplicate plan name '" + plan.name + "'");
    if (auto d = pn.Optional("description")) plan.description = d->String();
    plan.parts = parts;
    std::vector<bool> seen(parts.size(), false);
    for (const auto& [pname, tol] : pn["tolerances"].Map()) {
      auto it = part_index.find(pname);
      if (it == part_index.end()) tol.Fail("unknown part '" + pname + "'");
      seen[it->second] = true;
      tol.CheckKeys({"dtheta", "dd", "dr", "dalpha"});
      for (int p = 0; p < 4; ++p) {
        const YamlNode v = tol[DhErrorName(p)];
        plan.parts[it->second].features[p].tolerance = v.Tolerance(out.units, DhIsAngular(p));
      }
    }
    for (size_t i = 0; i < parts.size(); ++i)
      if (!seen[i]) pn["tolerances"].Fail("no tolerances for part '" + parts[i].name + "'");
    if (auto fo = pn.Optional("features")) {
      for (const auto& [pname, per] : fo->Map()) {
        auto it = part_index.find(pname);
        if (it == part_index.end()) per.Fail("unknown part '" + pname + "'");
        for (const auto& [param, settings] : per.Map()) {
          const int p = DhIndexByName(param);
          if (p < 0) settings.Fail("unknown parameter '" + param + "' (expected dtheta, dd, dr or dalpha)");
          ReadFeatureSettings(settings, &plan.parts[it->second].features[p], plan, DhIsAngular(p) ? au : lu, DhIsAngular(p));
        }
      }
    }
    out.plans.push_back(plan);
  }
  if (out.plans.empty()) root["plans"].Fail("the file holds no plan");
  return out;
}

PlanFile LoadPlanFile(const std::string& path, const Head& head) {
  return ParsePlanFile(YamlNode::LoadFile(path), head);
}

std::string FormatPlanFile(const std::vector<TolerancePlan>& plans, const Head& head,
                           const FileUnits& units, const std::string& header_comment) {
  std::ostringstream os;
  const auto N = [](double v) { return ExactNumber(v); };
  const auto Q = [](const std::string& t) { return YamlQuote(t); };
  std::istringstream hc(header_comment);
  for (std::string line; std::getline(hc, line);) os << "# " << line << "\n";
  os << "units: {length: " << units.length.name << ", angle: " << units.angle.name << "}\n";
  const TolerancePlan& first = plans.front();
  os << "cost: {angle_reference_length_mm: " << N(first.conversion.angle_reference_length_mm)
     << ", angular_cost_factor: " << N(first.conversion.angular_cost_factor) << "}\n";
  bool any_custom = false;
  for (const CostModel& m : first.cost_models) {
    if (FindTable2CostModel(m.name)) continue;
    if (!any_custom) os << "cost_models:\n";
    any_custom = true;
    os << "  - {name: " << Q(m.name) << ", unit: mm, ";
    if (m.kind == CostModel::Kind::kExponential)
      os << "type: exponential, A: " << N(m.A) << ", k: " << N(m.k) << ", delta0: " << N(m.delta0) << ", g0: " << N(m.g0);
    else
      os << "type: " << (m.kind == CostModel::Kind::kReciprocal ? "reciprocal" : "reciprocal_square")
         << ", a: " << N(m.a) << ", b: " << N(m.b);
    os << ", delta_a: " << N(m.delta_a) << ", delta_b: " << N(m.delta_b) << "}\n";
  }
  auto feature_settings = [&units](const Feature& f, int p) {
    std::ostringstream s;
    s << "{cost_model: " << (f.cost_model.empty() ? "none" : YamlQuote(f.cost_model))
      << ", manufacturing: " << (f.manufacturing ? "true" : "false");
    if (f.free) s << ", free: true";
    if (!f.tie.empty()) s << ", tie: " << YamlQuote(f.tie);
    if (f.rough_tolerance > 0) s << ", rough: " << ExactNumber(f.rough_tolerance / (DhIsAngular(p) ? units.angle.radians : units.length.millimetres));
    s << "}";
    return s.str();
  };
  os << "features:\n";
  for (int p = 0; p < 4; ++p)
    os << "  " << DhErrorName(p) << ": " << feature_settings(first.parts.front().features[p], p) << "\n";
  os << "parts:\n";
  for (const PlanPart& part : first.parts) {
    os << "  - {name: " << Q(part.name) << ", links: [";
    for (size_t i = 0; i < part.links.size(); ++i)
      os << (i ? ", " : "") << Q(head.links()[part.links[i]].name);
    os << "], quantity: " << part.quantity << "}\n";
  }
  os << "plans:\n";
  for (const TolerancePlan& plan : plans) {
    os << "  - name: " << Q(plan.name) << "\n";
    if (!plan.description.empty()) os << "    description: " << Q(plan.description) << "\n";
    os << "    tolerances:\n";
    for (const PlanPart& part : plan.parts) {
      os << "      " << Q(part.name) << ": {";
      for (int p = 0; p < 4; ++p) {
        const double scale = DhIsAngular(p) ? units.angle.radians : units.length.millimetres;
        os << (p ? ", " : "") << DhErrorName(p) << ": " << N(part.features[p].tolerance / scale);
      }
      os << "}\n";
    }
    os << "    features:\n";
    for (const PlanPart& part : plan.parts) {
      os << "      " << Q(part.name) << ":\n";
      for (int p = 0; p < 4; ++p) os << "        " << DhErrorName(p) << ": " << feature_settings(part.features[p], p) << "\n";
    }
  }
  return os.str();
}

}  // namespace avs::io
