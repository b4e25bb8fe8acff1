// As-built head files (written by `avs identify`, read by check, design, evaluate, kinematics,
// simulate: model/io/head_file.h AsBuiltBlock). A file with an as_built block that loads is
// written again (io::FormatAsBuiltHeadFile, as identify writes it) and must read back to the same
// link errors, σ, determined flags, mounts, target, intrinsics and covariances.
#include <cmath>
#include <cstdlib>
#include <optional>

#include "fuzz_common.h"
#include "model/io/head_file.h"
#include "model/io/head_writer.h"

namespace {

// Equal, or both NaN; written with 17 significant digits in the file's units, so a value comes
// back within a few ulps of the unit conversion.
bool Same(double a, double b) {
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b);
  if (std::isinf(a) || std::isinf(b)) return a == b;
  return std::abs(a - b) <= 1e-12 * std::max({1.0, std::abs(a), std::abs(b)});
}

bool Same(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return false;
  for (Eigen::Index i = 0; i < a.size(); ++i)
    if (!Same(a.data()[i], b.data()[i])) return false;
  return true;
}

void Fail(const char* what, const std::string& text) {
  std::fprintf(stderr, "a written as-built file does not read back the same (%s):\n%s\n", what, text.c_str());
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace avs;
  const std::string text(reinterpret_cast<const char*>(data), size);
  avs::fuzz::Load([&] {
    const io::HeadFile hf = io::ParseHeadFile(io::YamlNode::LoadString(text, "as_built.yaml"));
    if (!hf.as_built) return;
    const io::AsBuiltBlock& a = *hf.as_built;
    (void)hf.ModelForUse();  // what every command does next
    const std::string written = io::FormatAsBuiltHeadFile(text, hf.head, hf.units, a);
    std::optional<io::HeadFile> read;
    try {
      read = io::ParseHeadFile(io::YamlNode::LoadString(written, "written.yaml"));
    } catch (const io::InputError& e) {
      std::fprintf(stderr, "%s\n", e.what());
      Fail("refused", written);
    }
    const io::HeadFile& back = *read;
    if (!back.as_built) Fail("no as_built block", written);
    const io::AsBuiltBlock& b = *back.as_built;
    if (!Same(a.link_errors, b.link_errors)) Fail("link errors", written);
    if (!Same(a.link_error_sigma, b.link_error_sigma)) Fail("sigma", written);
    if (a.determined != b.determined || a.weak != b.weak) Fail("determined / weak", written);
    if (!Same(a.covariance, b.covariance) || !Same(a.estimable_covariance, b.estimable_covariance)) Fail("covariance", written);
    if (a.combinations.size() != b.combinations.size()) Fail("combinations", written);
    if (a.noise_trusted != b.noise_trusted || a.source != b.source) Fail("noise / source", written);
    if (a.mounts.size() != b.mounts.size()) Fail("mounts", written);
    for (size_t i = 0; i < a.mounts.size(); ++i)
      if (!Same(a.mounts[i].matrix(), b.mounts[i].matrix())) Fail("mount", written);
    if (a.target.has_value() != b.target.has_value()) Fail("target", written);
    if (a.intrinsics.size() != b.intrinsics.size()) Fail("intrinsics", written);
    for (size_t i = 0; i < a.intrinsics.size(); ++i) {
      const io::AsBuiltIntrinsics &p = a.intrinsics[i], &q = b.intrinsics[i];
      if (p.estimated != q.estimated || p.width != q.width || p.height != q.height) Fail("intrinsics", written);
      for (int k = 0; k < io::kAsBuiltIntrinsicsSize; ++k)
        if (!Same(p.values[k], q.values[k]) || !Same(p.sigma[k], q.sigma[k])) Fail("intrinsics values", written);
    }
  });
  return 0;
}
