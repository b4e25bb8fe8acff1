#include "model/head.h"

#include <algorithm>

namespace avs {

Head::Head(std::string name, std::vector<Joint> joints, std::vector<Link> links,
           std::vector<Camera> cameras)
    : name_(std::move(name)),
      joints_(std::move(joints)),
      links_(std::move(links)),
      cameras_(std::move(cameras)) {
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
  }
  if (cameras_.empty()) throw HeadError("head '" + name_ + "' has no camera");
  for (const Camera& c : cameras_) {
    if (c.link < 0 || c.link >= num_links())
      throw HeadError("camera '" + c.name + "': link index out of range");
    if (!(c.focal_length > 0)) throw HeadError("camera '" + c.name + "': focal length must be > 0");
    std::vector<int> chain;
    for (int i = c.link; i >= 0; i = links_[i].parent) chain.push_back(i);
    std::reverse(chain.begin(), chain.end());
    chains_.push_back(std::move(chain));
  }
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
  return Head(name_, joints_, std::move(links), std::move(cameras));
}

}  // namespace avs
