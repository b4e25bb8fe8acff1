#include "model/io/head_writer.h"

#include <cmath>
#include <cstdio>
#include <sstream>

namespace avs::io {

namespace {

std::string Num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}


}  // namespace

std::string FormatAsBuiltBlock(const Head& head, const FileUnits& units, const AsBuiltBlock& b) {
  if (b.link_errors.size() != head.num_errors()) throw std::invalid_argument("as-built block: wrong number of link errors");
  std::ostringstream s;
  s << "\nas_built:\n";
  s << "  # Written by avs identify. Values and sigma in the file's units (" << units.length.name << ", "
    << units.angle.name << "); determined: false: the data could not measure it (no sigma).\n";
  s << "  source: " << YamlQuote(b.source) << "\n";
  s << "  link_errors:\n";
  for (int l = 0; l < head.num_links(); ++l) {
    s << "    " << YamlQuote(head.links()[l].name) << ":\n";
    for (int p = 0; p < 4; ++p) {
      const int k = 4 * l + p;
      const double scale = DhIsAngular(p) ? units.angle.radians : units.length.millimetres;
      const bool det = k < static_cast<int>(b.determined.size()) && b.determined[k];
      s << "      " << DhErrorName(p) << ": {value: " << Num(b.link_errors[k] / scale);
      if (det && std::isfinite(b.link_error_sigma[k])) s << ", sigma: " << Num(b.link_error_sigma[k] / scale);
      s << ", determined: " << (det && std::isfinite(b.link_error_sigma[k]) ? "true" : "false");
      if (!det && k < static_cast<int>(b.weak.size()) && !b.weak[k].empty()) s << ", weak: " << YamlQuote(b.weak[k]);
      s << "}\n";
    }
  }
  if (!b.mounts.empty()) {
    s << "  mounts:\n";
    for (int c = 0; c < head.num_cameras(); ++c) {
      const Eigen::Matrix3d r = b.mounts[c].linear();
      const Eigen::Vector3d t = b.mounts[c].translation() / units.length.millimetres;
      s << "    " << YamlQuote(head.cameras()[c].name) << ":\n      rotation: {matrix: [";
      for (int i = 0; i < 3; ++i)
        s << (i ? ", " : "") << "[" << Num(r(i, 0)) << ", " << Num(r(i, 1)) << ", " << Num(r(i, 2)) << "]";
      s << "]}\n      translation: [" << Num(t.x()) << ", " << Num(t.y()) << ", " << Num(t.z()) << "]\n";
    }
  }
  if (b.covariance.size() > 0) {
    s << "  # covariance, internal units (rad, mm): the link errors, link-major [dtheta, dd, dr, dalpha],\n"
         "  # then each camera's mount correction (tx, ty, tz mm; rx, ry, rz rad; right-multiplied, camera frame)\n";
    s << "  covariance:\n";
    for (int i = 0; i < b.covariance.rows(); ++i) {
      s << "    - [";
      for (int j = 0; j < b.covariance.cols(); ++j) s << (j ? ", " : "") << Num(b.covariance(i, j));
      s << "]\n";
    }
  }
  s << "  noise: {trusted: " << (b.noise_trusted ? "true" : "false") << ", note: " << YamlQuote(b.noise) << "}\n";
  if (!b.combinations.empty()) {
    s << "  # link-error combinations the data measure although their terms are not measured one by one;\n"
         "  # coefficients, value and sigma in internal units (rad, mm; the value in the first term's unit)\n";
    s << "  combinations:\n";
    for (const LinkCombination& c : b.combinations) {
      s << "    - {terms: {";
      for (size_t t = 0; t < c.terms.size(); ++t)
        s << (t ? ", " : "") << YamlQuote(head.ErrorLabel(c.terms[t].first)) << ": " << Num(c.terms[t].second);
      s << "}, value: " << Num(c.value) << ", sigma: " << Num(c.sigma) << "}\n";
    }
  }
  if (b.estimable_covariance.size() > 0) {
    s << "  # covariance of the measured link errors (in index order), then the combinations; internal units\n";
    s << "  estimable_covariance:\n";
    for (int i = 0; i < b.estimable_covariance.rows(); ++i) {
      s << "    - [";
      for (int j = 0; j < b.estimable_covariance.cols(); ++j) s << (j ? ", " : "") << Num(b.estimable_covariance(i, j));
      s << "]\n";
    }
  }
  return s.str();
}

std::string FormatAsBuiltHeadFile(const std::string& original_text, const Head& head, const FileUnits& units,
                                  const AsBuiltBlock& block) {
  std::istringstream in(original_text);
  std::ostringstream out;
  std::string line;
  bool skipping = false;
  while (std::getline(in, line)) {
    const bool top_level = !line.empty() && line[0] != ' ' && line[0] != '\t' && line[0] != '#';
    if (top_level) skipping = line.rfind("as_built:", 0) == 0;
    if (!skipping) out << line << "\n";
  }
  std::string text = out.str();
  while (text.size() >= 2 && text[text.size() - 1] == '\n' && text[text.size() - 2] == '\n') text.pop_back();
  return text + FormatAsBuiltBlock(head, units, block);
}

}  // namespace avs::io
