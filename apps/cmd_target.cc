// avs target: a printable board of a target of any kind: AprilTag grid, chessboard, ChArUco
// (calib/board.h).
#include <filesystem>
#include <iostream>

#include "apps/command.h"
#include "apps/flags.h"
#include "calib/board.h"
#include "model/io/atomic_file.h"

DEFINE_double(target_dpi, 300, "resolution of a PNG board, dots per inch (72 to 2400)");
DEFINE_string(paper, "", "check the board fits this paper with its margins: A4, A3, letter or WxHmm (e.g. 600x900mm)");

namespace avs::app {
namespace {

int RunTarget() {
  if (FLAGS_target.empty() || FLAGS_out.empty()) {
    std::cerr << "avs target: --target (a target file) and --out (board.pdf, .svg or .png) are required\n";
    return kExitBadInput;
  }
  const calib::Target t = calib::LoadTargetFile(FLAGS_target);
  if (!FLAGS_paper.empty()) {
    const auto paper = calib::ParsePaper(FLAGS_paper);
    if (!paper) {
      std::cerr << "avs target: --paper: expected A4, A3, letter or WxHmm (e.g. 600x900mm), got '" << FLAGS_paper << "'\n";
      return kExitBadInput;
    }
    const calib::PaperFit fit = calib::FitOnPaper(t, *paper);
    if (!fit.fits) {
      std::cerr << "avs target: " << FLAGS_target << ": " << fit.advice << "\n";
      return kExitBadInput;  // nothing written: a board scaled to fit would have the wrong size
    }
    std::cout << "avs target: " << fit.advice << "\n";
  }
  const std::string ext = std::filesystem::path(FLAGS_out).extension().string();
  const std::string title = "avs target " + std::filesystem::path(FLAGS_target).filename().string();
  std::string bytes;
  if (ext == ".pdf") {
    bytes = calib::BoardPdf(t, title);
  } else if (ext == ".svg") {
    bytes = calib::BoardSvg(t, title);
  } else if (ext == ".png") {
    if (!(FLAGS_target_dpi >= 72 && FLAGS_target_dpi <= 2400)) {
      std::cerr << "avs target: --target_dpi must be 72 to 2400\n";
      return kExitBadInput;
    }
    bytes = calib::BoardPng(t, title, FLAGS_target_dpi);
  } else {
    std::cerr << "avs target: --out must end in .pdf, .svg or .png, got '" << FLAGS_out << "'\n";
    return kExitBadInput;
  }
  io::WriteFileAtomically(FLAGS_out, bytes, {FLAGS_target});
  const calib::BoardPage page = calib::LayoutBoard(t);
  const std::string what = t.is_apriltag() ? t.family + " tags"
                           : t.kind == calib::TargetKind::kCharuco ? "ChArUco squares (" + t.dictionary + ")"
                                                                   : "chessboard squares";
  std::cout << "avs target: " << FLAGS_out << ": " << t.rows << " x " << t.cols << " " << what << " on a " << page.width_mm << " x " << page.height_mm << " mm page (print at 100 %; scale bar " << page.scale_bar_mm
            << " mm)\n";
  return kExitOk;
}

AVS_COMMAND("target", "write a printable AprilTag, chessboard or ChArUco board (PDF, SVG or PNG) at exact size",
            "avs target --target=datasets/targets/triclops-6x8.yaml --paper A3 --out=board.pdf",
            {"target", "out", "target_dpi", "paper"}, RunTarget);

}  // namespace
}  // namespace avs::app
