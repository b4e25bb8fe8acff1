#include "model/head.h"

#include <cmath>

#include <algorithm>

namespace avs {

Head::Head(std::string name, std::vector<Joint> joints, std::vector<Link> links,
           std::vector<Camera> cameras, std::vector<TargetMount> targets)
    : name_(std::move(name)),
      joints_(std::move(joints)),
      links_(std::move(links)),
      cameras_(std::move(cameras)),
      targets_(std::move(targets)) {
  for (const Joint& j : joints_) {
    if (!(j.lower <= j.upper))
      throw HeadError("joint '" + j.name + "': lower limit above upper limit");
  }
  for (int i = 0; i < num_links(); ++i) {
    const Link& l = links_[i];
    if (l.parent >= i || l.parent < -1)
      throw HeadError("link '" + l.name + "': parent must be an earlier link or the base");
    if (l.joint < -1 || l.joint >= num_joints())
      throw HeadError("link '" + l.name + "': joint index out of range");
    alpha_cos_sin_.push_back({std::cos(l.nominal.alpha), std::sin(l.nominal.alpha)});
    theta_cos_sin_.push_back({std::cos(l.nominal.theta), std::sin(l.nominal.theta)});
  }
  if (cameras_.empty()) throw HeadError("head '" + name_ + "' has no camera");
  for (const Camera& c : cameras_) {
    if (c.link < -1 || c.link >= num_links())
      throw HeadError("camera '" + c.name + "': link index out of range");
    if (!(c.focal_length > 0)) throw HeadError("camera '" + c.name + "': focal length must be > 0");
    chains_.push_back(ChainTo(c.link));
  }
  for (const TargetMount& t : targets_) {
    if (t.placement == TargetPlacement::kOnLink ? (t.link < 0 || t.link >= num_links()) : t.link != -1)
      throw HeadError("target '" + t.name + "': link index out of range for a " +
                      TargetPlacementName(t.placement) + " target");
  }
}

const char* TargetPlacementName(TargetPlacement placement) {
  switch (placement) {
    case TargetPlacement::kStatic: return "static";
    case TargetPlacement::kOnLink: return "on-link";
    case TargetPlacement::kFree: return "free";
  }
  return "?";
}

std::vector<int> Head::ChainTo(int link) const {
  std::vector<int> chain;
  for (int i = link; i >= 0; i = links_[i].parent) chain.push_back(i);
  std::reverse(chain.begin(), chain.end());
  return chain;
}

int Head::FindJoint(const std::string& name) const {
  for (int i = 0; i < num_joints(); ++i)
    if (joints_[i].name == name) return i;
  return -1;
}
int Head::FindLink(const std::string& name) const {
  for (int i = 0; i < num_links(); ++i)
    if (links_[i].name == name) return i;
  return -1;
}
int Head::FindCamera(const std::string& name) const {
  for (int i = 0; i < num_cameras(); ++i)
    if (cameras_[i].name == name) return i;
  return -1;
}

std::string Head::ErrorLabel(int k) const {
  return std::string(DhErrorName(k % 4)) + "[" + links_[k / 4].name + "]";
}

DhParameters Head::LinkParameters(int link, const Eigen::VectorXd& q,
                                  const Eigen::VectorXd* errors) const {
  const Link& l = links_[link];
  DhParameters p = l.nominal;
  if (l.joint >= 0) {
    if (joints_[l.joint].type == JointType::kRevolute)
      p.theta += q[l.joint];
    else
      p.d += q[l.joint];
  }
  if (errors) {
    const int k = 4 * link;
    p.theta += (*errors)[k + kTheta];
    p.d += (*errors)[k + kD];
    p.r += (*errors)[k + kR];
    p.alpha += (*errors)[k + kAlpha];
  }
  return p;
}

Eigen::VectorXd Head::MidJoints() const {
  Eigen::VectorXd q(num_joints());
  for (int i = 0; i < num_joints(); ++i) q[i] = 0.5 * (joints_[i].lower + joints_[i].upper);
  return q;
}

Head Head::WithErrors(const Eigen::VectorXd& errors,
                      const std::vector<Eigen::Isometry3d>& link_from_camera) const {
  if (errors.size() != num_errors()) throw HeadError("link-error vector has the wrong size");
  std::vector<Link> links = links_;
  for (int i = 0; i < num_links(); ++i) {
    links[i].nominal.theta += errors[4 * i + kTheta];
    links[i].nominal.d += errors[4 * i + kD];
    links[i].nominal.r += errors[4 * i + kR];
    links[i].nominal.alpha += errors[4 * i + kAlpha];
  }
  std::vector<Camera> cameras = cameras_;
  if (!link_from_camera.empty()) {
    if (static_cast<int>(link_from_camera.size()) != num_cameras())
      throw HeadError("one mount per camera expected");
    for (int c = 0; c < num_cameras(); ++c) cameras[c].link_from_camera = link_from_camera[c];
  }
  return Head(name_, joints_, std::move(links), std::move(cameras), targets_);
}

}  // namespace avs
