#pragma once
// URDF in and out (docs/formats.md): a head from the joint chain of a robot description, and the
// as-built head written back into that description as calibrated joint origins and camera frames.
//
// Why a URDF layer of its own: reading URDF takes urdfdom (the maintained ROS parser; Debian's
// liburdfdom-dev) and writing it back takes its TinyXML, dependencies the rest of avs does not
// need, so the layer is optional (AVS_BUILD_URDF), like model/io and calib.
//
// The conversion (docs/formats.md, "URDF to DH"): the moving joints from the base link to each
// camera frame become DH links (eq. 1) by the standard axis-to-DH construction: link k's frame
// has z along joint k+1's axis, x along the common normal of the two axes. Where the base frame's
// z is not the first axis a fixed link comes first. Consecutive axes within kParallelAxesRad of
// parallel (where the common normal is not unique, or runs off to infinity: DH is ill-conditioned,
// Hayati 1983) get the documented choice: the driven link goes to where the next axis crosses its
// plane z = 0 (d = 0, α = 0), and a fixed link follows, rotated 90° about z (or about the small
// tilt between the axes), whose dα carries the tilt DH otherwise lacks (Hayati's β); its dθ and dd
// repeat the next link's, which the identifiability analysis reports. A joint whose chain branches
// (a tilt carrying both vergence joints) drives one link per branch, as TRICLOPS's tilt does.
// Everything is exact: the imported head's camera poses equal the URDF's forward kinematics at
// every joint value (tests/urdf/urdf_import_test.cc, 1e-12).
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "model/head.h"
#include "model/io/head_file.h"

namespace avs::urdfio {

// Consecutive joint axes closer than this to parallel (or anti-parallel) use the parallel-axes
// construction above: 1°, where the common normal's foot is already ~57 offsets away.
inline constexpr double kParallelAxesRad = 0.017453292519943295;

struct ImportOptions {
  std::string base;                        // the URDF link that becomes the head's base frame
  std::vector<std::string> camera_frames;  // URDF links, one per camera
  std::vector<std::string> camera_names;   // head camera names; empty: the frame names less "_optical_frame"
  double focal_length_mm = 0;              // every camera's (a URDF does not carry it); > 0
};

// How the head's pieces sit in the URDF, for writing an as-built head back (ExportUrdf).
struct UrdfJointFrame {
  std::string joint;               // a moving URDF joint on a camera chain
  int dh_parent = -1;              // the head link whose frame has z along this joint's axis (-1: base)
  Eigen::Isometry3d dh_parent_from_child = Eigen::Isometry3d::Identity();  // the joint's child link frame at q = 0
};
struct UrdfCameraFrame {
  std::string frame;               // the URDF link of the camera
  std::string joint;               // the URDF joint whose child it is
  Eigen::Isometry3d frame_from_camera = Eigen::Isometry3d::Identity();  // identity for an _optical_frame
};

struct ImportedHead {
  Head head;
  std::vector<UrdfJointFrame> joints;
  std::vector<UrdfCameraFrame> cameras;  // head camera order
  std::vector<std::string> notes;        // decisions a person should know about (printed by the command)
};

// Reads `path` with urdfdom. Throws io::InputError naming the file, the line of the element, the
// element and what was expected: no path from the base to a camera frame, a mimic, floating or
// planar joint on a chain, a continuous joint without <limit lower upper>, unknown links.
ImportedHead ImportUrdf(const std::string& path, const ImportOptions& options);

// The head file text of an import, in mm and deg, with a comment saying where it came from.
std::string FormatImportedHead(const ImportedHead& imported, const std::string& urdf_path,
                               const ImportOptions& options);

// The nominal URDF at `urdf_path` with the origins of every moving joint on the camera chains and
// of each camera frame's joint replaced so that its forward kinematics is `as_built`'s (a head
// imported from this URDF with these options, plus identified link errors and mounts). Everything else in
// the file (visuals, inertia, other joints, comments) is kept. Throws io::InputError when
// the head file is not a head of this URDF (links or nominal parameters differ) or when a camera
// frame hangs directly from a moving joint (its mount could not be written).
// `head_file`'s nominal head must be the import's (same links and parameters to 1e-9); its
// ModelForUse() (the as-built head) is what is written.
std::string ExportUrdf(const std::string& urdf_path, const ImportOptions& options, const io::HeadFile& head_file);

// Parses URDF text with urdfdom (throws io::InputError with urdfdom's own message); for tests and
// for checking an export before it is written.
void CheckUrdfText(const std::string& xml, const std::string& what);

}  // namespace avs::urdfio
