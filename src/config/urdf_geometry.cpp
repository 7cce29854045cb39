// Drive geometry, sign factors and the seed's wheel model from a URDF (urdfdom).
#include "diff_drive_can/config/urdf_geometry.h"

#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <exception>
#include <sstream>

namespace diff_drive_can {

const char* toString(UrdfStatus status) {
  switch (status) {
    case UrdfStatus::ok:
      return "ok";
    case UrdfStatus::parse_error:
      return "parse error";
    case UrdfStatus::bad_base_frame:
      return "bad base frame";
    case UrdfStatus::missing_joint:
      return "missing joint";
    case UrdfStatus::bad_joint_type:
      return "bad joint type";
    case UrdfStatus::not_rigid:
      return "wheel not rigidly attached";
    case UrdfStatus::no_wheel_geometry:
      return "no wheel geometry";
    case UrdfStatus::bad_wheel_size:
      return "bad wheel size";
    case UrdfStatus::bad_wheel_geometry:
      return "bad wheel geometry";
    case UrdfStatus::bad_axis:
      return "bad axis";
    case UrdfStatus::not_coaxial:
      return "wheels not coaxial";
    case UrdfStatus::swapped_wheels:
      return "wheels swapped";
    case UrdfStatus::not_on_ground:
      return "wheels not on one ground plane";
    case UrdfStatus::not_differential_drive:
      return "not a differential drive";
  }
  return "unknown";
}

namespace {

using JointPtr = urdf::JointConstSharedPtr;

template <typename Result>
Result fail(UrdfStatus status, const std::string& offending, const std::string& message) {
  Result r;
  r.status = status;
  r.offending = offending;
  r.message = message;
  return r;
}

template <typename To, typename From>
To copyError(const From& from) {
  To to;
  static_cast<UrdfResult&>(to) = static_cast<const UrdfResult&>(from);
  return to;
}

const char* jointTypeName(int type) {
  switch (type) {
    case urdf::Joint::REVOLUTE:
      return "revolute";
    case urdf::Joint::CONTINUOUS:
      return "continuous";
    case urdf::Joint::PRISMATIC:
      return "prismatic";
    case urdf::Joint::FLOATING:
      return "floating";
    case urdf::Joint::PLANAR:
      return "planar";
    case urdf::Joint::FIXED:
      return "fixed";
    default:
      return "unknown";
  }
}

bool rotates(const JointPtr& j) {
  return j->type == urdf::Joint::CONTINUOUS || j->type == urdf::Joint::REVOLUTE;
}

Eigen::Isometry3d toIsometry(const urdf::Pose& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z)
                   .normalized()
                   .toRotationMatrix();
  T.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  return T;
}

Eigen::Vector3d toVector(const urdf::Vector3& v) { return Eigen::Vector3d(v.x, v.y, v.z); }

std::string formatVector(const Eigen::Vector3d& v) {
  std::ostringstream s;
  s << "[" << v.x() << " " << v.y() << " " << v.z() << "]";
  return s.str();
}

/// Poses at zero joint angles, relative to the base frame.
class Kinematics {
 public:
  Kinematics(const urdf::ModelInterface& model, const std::string& base)
      : model_(model), base_(base), T_base_root_(rootPose(base).inverse()) {}

  /// Parent joints from `link` up to the root, nearest first.
  std::vector<JointPtr> chainToRoot(const std::string& link) const {
    std::vector<JointPtr> chain;
    urdf::LinkConstSharedPtr l = model_.getLink(link);
    while (l && l->parent_joint && chain.size() <= model_.joints_.size()) {
      chain.push_back(l->parent_joint);
      l = model_.getLink(l->parent_joint->parent_link_name);
    }
    return chain;
  }

  /// The joints between the base frame and `link` (either direction).
  std::vector<JointPtr> path(const std::string& link) const {
    std::vector<JointPtr> up = chainToRoot(link), base_up = chainToRoot(base_);
    while (!up.empty() && !base_up.empty() && up.back()->name == base_up.back()->name) {
      up.pop_back();
      base_up.pop_back();
    }
    up.insert(up.end(), base_up.begin(), base_up.end());
    return up;
  }

  /// ᴮT_link: the link frame in the base frame.
  Eigen::Isometry3d pose(const std::string& link) const { return T_base_root_ * rootPose(link); }

  const std::string& base() const { return base_; }

 private:
  Eigen::Isometry3d rootPose(const std::string& link) const {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    for (const JointPtr& j : chainToRoot(link)) {
      T = toIsometry(j->parent_to_joint_origin_transform) * T;
    }
    return T;
  }

  const urdf::ModelInterface& model_;
  std::string base_;
  Eigen::Isometry3d T_base_root_;
};

/// The first collision cylinder or sphere of a link.
struct WheelShape {
  bool found = false;
  bool sphere = false;
  double radius = 0.0;                                             ///< [m]
  double length = 0.0;                                             ///< cylinder length [m]
  Eigen::Isometry3d T_link_shape = Eigen::Isometry3d::Identity();  ///< collision origin
};

WheelShape wheelShape(const urdf::Link& link) {
  std::vector<urdf::CollisionSharedPtr> collisions = link.collision_array;
  if (collisions.empty() && link.collision) collisions.push_back(link.collision);
  WheelShape shape;
  for (const auto& c : collisions) {
    if (!c || !c->geometry) continue;
    if (c->geometry->type == urdf::Geometry::CYLINDER) {
      const auto* cyl = static_cast<const urdf::Cylinder*>(c->geometry.get());
      shape.radius = cyl->radius;
      shape.length = cyl->length;
    } else if (c->geometry->type == urdf::Geometry::SPHERE) {
      shape.sphere = true;
      shape.radius = static_cast<const urdf::Sphere*>(c->geometry.get())->radius;
    } else {
      continue;
    }
    shape.found = true;
    shape.T_link_shape = toIsometry(c->origin);
    return shape;
  }
  return shape;
}

/// Lowest point of a shape above the base's xy plane [m]: centre − r (sphere), centre −
/// r·√(1 − a_z²) − (h/2)·|a_z| (cylinder with unit axis a).
double lowestPoint(const WheelShape& s, const Eigen::Isometry3d& T_base_shape) {
  const double z = T_base_shape.translation().z();
  if (s.sphere) return z - s.radius;
  const double a_z = std::abs(T_base_shape.linear().col(2).z());
  return z - s.radius * std::sqrt(std::max(0.0, 1.0 - a_z * a_z)) - 0.5 * s.length * a_z;
}

bool namedCastor(const std::string& name) {
  std::string lower = name;
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return lower.find("caster") != std::string::npos || lower.find("castor") != std::string::npos;
}

UrdfResult readDriveWheel(const urdf::ModelInterface& model, const Kinematics& kin,
                          const std::string& joint_name, double tol, UrdfWheel* wheel) {
  std::ostringstream msg;
  const JointPtr joint = model.getJoint(joint_name);
  if (!joint) {
    msg << "joint '" << joint_name << "' not found in URDF robot '" << model.getName() << "'";
    return fail<UrdfResult>(UrdfStatus::missing_joint, joint_name, msg.str());
  }
  if (!rotates(joint)) {
    msg << "joint '" << joint_name << "' is " << jointTypeName(joint->type)
        << ", a wheel joint must be continuous or revolute";
    return fail<UrdfResult>(UrdfStatus::bad_joint_type, joint_name, msg.str());
  }
  for (const JointPtr& j : kin.path(joint->parent_link_name)) {
    if (j->type == urdf::Joint::FIXED) continue;
    msg << "joint '" << j->name << "' between base frame '" << kin.base() << "' and wheel joint '"
        << joint_name << "' is " << jointTypeName(j->type) << ", expected fixed";
    return fail<UrdfResult>(UrdfStatus::not_rigid, j->name, msg.str());
  }
  const Eigen::Vector3d axis_joint = toVector(joint->axis);
  if (!(axis_joint.norm() > tol)) {
    msg << "joint '" << joint_name << "' has a zero axis";
    return fail<UrdfResult>(UrdfStatus::bad_axis, joint_name, msg.str());
  }
  const urdf::LinkConstSharedPtr link = model.getLink(joint->child_link_name);
  const WheelShape shape = link ? wheelShape(*link) : WheelShape{};
  if (!shape.found) {
    msg << "link '" << joint->child_link_name << "' of joint '" << joint_name
        << "' has no collision cylinder or sphere to take the wheel radius from";
    return fail<UrdfResult>(UrdfStatus::no_wheel_geometry, joint_name, msg.str());
  }
  const char* kind = shape.sphere ? "sphere" : "cylinder";
  if (!(shape.radius > 0.0) || !std::isfinite(shape.radius) ||
      (!shape.sphere && (!(shape.length > 0.0) || !std::isfinite(shape.length)))) {
    msg << "collision " << kind << " of link '" << link->name << "' (joint '" << joint_name
        << "') has radius " << shape.radius << " m";
    if (!shape.sphere) msg << " and length " << shape.length << " m";
    msg << ", both must be > 0";
    return fail<UrdfResult>(UrdfStatus::bad_wheel_size, joint_name, msg.str());
  }
  // The joint frame is the child link frame (at zero angle).
  const Eigen::Vector3d a_link = axis_joint.normalized();
  const Eigen::Vector3d p = shape.T_link_shape.translation();
  const double eccentricity = (p - p.dot(a_link) * a_link).norm();
  if (eccentricity > tol) {
    msg << "collision " << kind << " of link '" << link->name << "' is " << eccentricity
        << " m off the axis of joint '" << joint_name << "'";
    return fail<UrdfResult>(UrdfStatus::bad_wheel_geometry, joint_name, msg.str());
  }
  if (!shape.sphere && shape.T_link_shape.linear().col(2).cross(a_link).norm() > tol) {
    msg << "collision cylinder of link '" << link->name << "' is not along the axis "
        << formatVector(a_link) << " of joint '" << joint_name << "'";
    return fail<UrdfResult>(UrdfStatus::bad_wheel_geometry, joint_name, msg.str());
  }
  const Eigen::Isometry3d T_base_link = kin.pose(link->name);
  wheel->joint = joint_name;
  wheel->link = link->name;
  wheel->radius = shape.radius;
  wheel->width = shape.sphere ? 0.0 : shape.length;
  wheel->centre = T_base_link * p;
  wheel->axis = T_base_link.linear() * a_link;
  if (std::abs(wheel->axis.z()) > tol) {
    msg << "axis of joint '" << joint_name << "' is " << formatVector(wheel->axis)
        << " in base frame '" << kin.base() << "', not horizontal";
    return fail<UrdfResult>(UrdfStatus::bad_axis, joint_name, msg.str());
  }
  // Centre velocity q̇·a × (r·ẑ) = q̇·r·[a_y, −a_x, 0]: forward when q̇·a_y > 0.
  wheel->joint_to_seed = wheel->axis.y() >= 0.0 ? 1.0 : -1.0;
  return UrdfResult{};
}

bool parse(const std::string& xml, urdf::ModelInterfaceSharedPtr* model, UrdfResult* error) {
  try {
    *model = urdf::parseURDF(xml);
  } catch (const std::exception& e) {
    model->reset();
    error->message = std::string("URDF not readable: ") + e.what();
  }
  if (*model) return true;
  error->status = UrdfStatus::parse_error;
  if (error->message.empty()) error->message = "URDF not readable (urdfdom parseURDF failed)";
  return false;
}

}  // namespace

UrdfDiffDriveGeometry diffDriveGeometryFromUrdf(const urdf::ModelInterface& model,
                                                const std::string& right_joint,
                                                const std::string& left_joint,
                                                const UrdfOptions& options) {
  using R = UrdfDiffDriveGeometry;
  std::ostringstream msg;
  if (!model.getRoot()) return fail<R>(UrdfStatus::parse_error, "", "URDF has no root link");
  const std::string base = options.base_frame.empty() ? model.getRoot()->name : options.base_frame;
  if (!model.getLink(base)) {
    msg << "base frame '" << base << "' is not a link of URDF robot '" << model.getName() << "'";
    return fail<R>(UrdfStatus::bad_base_frame, base, msg.str());
  }
  const Kinematics kin(model, base);
  const double tol = options.tolerance;
  R g;
  g.base_frame = base;
  for (auto side : {std::make_pair(&right_joint, &g.right), std::make_pair(&left_joint, &g.left)}) {
    const UrdfResult r = readDriveWheel(model, kin, *side.first, tol, side.second);
    if (!r.ok()) return copyError<R>(r);
  }
  const UrdfWheel& D = g.right;
  const UrdfWheel& E = g.left;
  if (D.axis.cross(E.axis).norm() > tol) {
    msg << "axis " << formatVector(E.axis) << " of joint '" << E.joint
        << "' is not parallel to axis " << formatVector(D.axis) << " of joint '" << D.joint << "'";
    return fail<R>(UrdfStatus::bad_axis, E.joint, msg.str());
  }
  // Contact points: the centres projected on the ground plane (vertical wheel planes).
  const Eigen::Vector2d c_D = D.centre.head<2>(), c_E = E.centre.head<2>();
  const Eigen::Vector2d u = c_E - c_D;
  const Eigen::Vector2d a = D.axis.head<2>().normalized();
  const double off_axle = std::abs(a.x() * u.y() - a.y() * u.x());
  if (u.norm() <= tol || off_axle > tol) {
    msg << "wheels of joints '" << D.joint << "' and '" << E.joint << "' are not coaxial: the "
        << "contact point of '" << E.joint << "' is " << off_axle << " m off the axle of '"
        << D.joint << "'";
    return fail<R>(UrdfStatus::not_coaxial, E.joint, msg.str());
  }
  if (std::abs(a.y()) < 1.0 - tol) {
    msg << "axle of joints '" << D.joint << "' and '" << E.joint << "' runs along "
        << formatVector(D.axis) << ", not along the y axis of base frame '" << base
        << "' (x must point forward)";
    return fail<R>(UrdfStatus::bad_axis, D.joint, msg.str());
  }
  if (u.y() < 0.0) {
    msg << "right wheel joint '" << D.joint << "' (y = " << c_D.y() << " m) is left of left "
        << "wheel joint '" << E.joint << "' (y = " << c_E.y() << " m): swapped joint names?";
    return fail<R>(UrdfStatus::swapped_wheels, D.joint, msg.str());
  }
  const double ground_D = D.centre.z() - D.radius, ground_E = E.centre.z() - E.radius;
  if (std::abs(ground_D - ground_E) > options.ground_tolerance) {
    msg << "wheels of joints '" << D.joint << "' and '" << E.joint << "' touch the ground at "
        << "z = " << ground_D << " m and " << ground_E << " m in base frame '" << base << "'";
    return fail<R>(UrdfStatus::not_on_ground, E.joint, msg.str());
  }
  g.geometry.r_D = D.radius;
  g.geometry.r_E = E.radius;
  g.geometry.b = u.norm();
  g.axle_centre = 0.5 * (c_D + c_E);
  g.ground_z = 0.5 * (ground_D + ground_E);
  return g;
}

UrdfDiffDriveGeometry diffDriveGeometryFromUrdf(const std::string& urdf_xml,
                                                const std::string& right_joint,
                                                const std::string& left_joint,
                                                const UrdfOptions& options) {
  urdf::ModelInterfaceSharedPtr model;
  UrdfResult error;
  if (!parse(urdf_xml, &model, &error)) return copyError<UrdfDiffDriveGeometry>(error);
  return diffDriveGeometryFromUrdf(*model, right_joint, left_joint, options);
}

UrdfWheelModel wheelModelFromUrdf(const urdf::ModelInterface& model, const std::string& right_joint,
                                  const std::string& left_joint, const UrdfOptions& options) {
  UrdfWheelModel m;
  m.options = options;
  m.drive = diffDriveGeometryFromUrdf(model, right_joint, left_joint, options);
  if (!m.drive.ok()) {
    static_cast<UrdfResult&>(m) = m.drive;
    return m;
  }
  const double tol = options.tolerance;
  const double half_b = 0.5 * m.drive.geometry.b;
  for (const UrdfWheel* uw : {&m.drive.right, &m.drive.left}) {
    Wheel w;
    w.name = uw->joint;
    w.type = WheelType::fixed_standard;
    w.r = uw->radius;
    const double side = uw == &m.drive.right ? -1.0 : 1.0;
    const Eigen::Vector2d contact = m.drive.axle_centre + side * half_b * Eigen::Vector2d::UnitY();
    m.wheels.push_back(placeWheel(w, contact, uw->joint_to_seed * M_PI / 2.0));
    m.sources.push_back(uw->joint);
  }
  const Kinematics kin(model, m.drive.base_frame);
  std::vector<urdf::LinkSharedPtr> links;
  model.getLinks(links);
  for (const urdf::LinkSharedPtr& link : links) {
    if (link->name == m.drive.base_frame || link->name == m.drive.right.link ||
        link->name == m.drive.left.link) {
      continue;
    }
    const std::vector<JointPtr> path = kin.path(link->name);
    const bool on_drive_wheel = std::any_of(path.begin(), path.end(), [&](const JointPtr& j) {
      return j->name == right_joint || j->name == left_joint;
    });
    const WheelShape shape = wheelShape(*link);
    if (on_drive_wheel || !shape.found) continue;
    const Eigen::Isometry3d T_base_link = kin.pose(link->name);
    const Eigen::Isometry3d T_base_shape = T_base_link * shape.T_link_shape;
    const JointPtr parent = link->parent_joint;
    const bool on_rotating_joint = parent && rotates(parent);
    const bool named = namedCastor(link->name) || (parent && namedCastor(parent->name));
    const bool touching =
        std::abs(lowestPoint(shape, T_base_shape) - m.drive.ground_z) <= options.ground_tolerance;
    // Wheel-like: a named castor, a sphere on the ground, a cylinder on the ground that turns
    // on a continuous/revolute joint.
    if (!named && !(touching && (shape.sphere || on_rotating_joint))) continue;

    const std::string source = parent ? parent->name : link->name;
    std::ostringstream msg;
    if (!(shape.radius > 0.0) || !std::isfinite(shape.radius)) {
      msg << "collision " << (shape.sphere ? "sphere" : "cylinder") << " of support link '"
          << link->name << "' (joint '" << source << "') has radius " << shape.radius
          << " m, must be > 0";
      return fail<UrdfWheelModel>(UrdfStatus::bad_wheel_size, source, msg.str());
    }
    Wheel w;
    w.name = source;
    w.r = shape.radius;
    w.omega_r_measured = false;
    const Eigen::Vector2d centre = T_base_shape.translation().head<2>();
    const Eigen::Vector3d cylinder_axis = T_base_shape.linear().col(2);
    const bool rolls = !shape.sphere && on_rotating_joint && std::abs(cylinder_axis.z()) <= tol;
    JointPtr swivel;  // a vertical continuous/revolute joint between the base and the wheel
    for (const JointPtr& j : path) {
      if (j == parent || !rotates(j)) continue;
      const Eigen::Vector3d s_axis =
          kin.pose(j->child_link_name).linear() * toVector(j->axis).normalized();
      if (std::abs(std::abs(s_axis.z()) - 1.0) <= tol) swivel = j;
    }
    if (!rolls || (!swivel && named)) {
      // A ball, a slider, or a castor whose swivel is not modelled: α free, no constraint.
      w.type = WheelType::spherical;
      w = placeWheel(w, centre, 0.0);
      w.alpha = 0.0;  // free; 0 for the listing
      m.wheels.push_back(w);
      m.sources.push_back(source);
      continue;
    }
    const Eigen::Vector3d axis = T_base_link.linear() * toVector(parent->axis).normalized();
    if (axis.cross(cylinder_axis).norm() > tol) {
      msg << "collision cylinder of link '" << link->name << "' is not along the axis "
          << formatVector(axis) << " of joint '" << source << "'";
      return fail<UrdfWheelModel>(UrdfStatus::bad_wheel_geometry, source, msg.str());
    }
    const double psi = std::atan2(axis.y(), axis.x());
    if (!swivel) {
      w.type = WheelType::fixed_standard;  // rolls about its joint, cannot steer
      m.wheels.push_back(placeWheel(w, centre, psi));
      m.sources.push_back(source);
      continue;
    }
    // Castor: contact P = A + d·e_roll with A on the swivel axis; P − A must lie in the wheel
    // plane (no component along e_ax).
    const Eigen::Vector2d A = kin.pose(swivel->child_link_name).translation().head<2>();
    const Eigen::Vector2d e_ax(std::cos(psi), std::sin(psi)), e_roll(std::sin(psi), -std::cos(psi));
    const Eigen::Vector2d offset = centre - A;
    if (std::abs(offset.dot(e_ax)) > tol) {
      msg << "castor wheel of joint '" << source << "' is " << offset.dot(e_ax)
          << " m beside the plane through its swivel joint '" << swivel->name << "'";
      return fail<UrdfWheelModel>(UrdfStatus::bad_wheel_geometry, source, msg.str());
    }
    const double d = offset.dot(e_roll);
    w.type = std::abs(d) <= tol ? WheelType::steered_standard : WheelType::castor;
    m.wheels.push_back(placeCastor(w, A, psi, std::abs(d) <= tol ? 0.0 : d));
    m.sources.push_back(source);
  }
  return m;
}

UrdfWheelModel wheelModelFromUrdf(const std::string& urdf_xml, const std::string& right_joint,
                                  const std::string& left_joint, const UrdfOptions& options) {
  urdf::ModelInterfaceSharedPtr model;
  UrdfResult error;
  if (!parse(urdf_xml, &model, &error)) return copyError<UrdfWheelModel>(error);
  return wheelModelFromUrdf(*model, right_joint, left_joint, options);
}

UrdfDiffDriveCheck checkDifferentialDrive(const UrdfWheelModel& model) {
  UrdfDiffDriveCheck check;
  check.model = model;
  if (!model.ok()) {
    static_cast<UrdfResult&>(check) = model;
    return check;
  }
  const double tol = model.options.tolerance;
  check.mobility = mobility(model.wheels, tol);
  // The drive axle's sliding rows (wheels 0 and 1, both fixed): one row, [0 1 0] up to sign.
  Eigen::MatrixXd axle_rows(0, 3);
  for (size_t k = 0; k < check.mobility.C_1_wheel.size(); ++k) {
    if (check.mobility.C_1_wheel[k] >= 2) continue;
    axle_rows.conservativeResize(axle_rows.rows() + 1, 3);
    axle_rows.row(axle_rows.rows() - 1) = check.mobility.C_1.row(static_cast<Eigen::Index>(k));
  }
  const Eigen::MatrixXd drive_rows = independentRows(axle_rows, tol);
  for (size_t k = 0; k < check.mobility.C_1_wheel.size(); ++k) {
    const int i = check.mobility.C_1_wheel[k];
    if (i < 2) continue;
    Eigen::MatrixXd stacked(drive_rows.rows() + 1, 3);
    stacked << drive_rows, check.mobility.C_1.row(static_cast<Eigen::Index>(k));
    if (matrixRank(stacked, tol) == drive_rows.rows()) continue;
    const Wheel& w = model.wheels[i];
    const Eigen::RowVector3d row = check.mobility.C_1.row(static_cast<Eigen::Index>(k));
    std::ostringstream msg;
    msg << toString(w.type) << " wheel of joint '" << model.sources[i]
        << "' adds the sliding constraint " << formatVector(row.transpose())
        << "·ᴿq' = 0 to the drive axle's: δ_m = " << check.mobility.delta_m
        << ", a differential drive has δ_m = 2";
    static_cast<UrdfResult&>(check) =
        fail<UrdfResult>(UrdfStatus::not_differential_drive, model.sources[i], msg.str());
    return check;
  }
  if (check.mobility.delta_m != 2) {  // unreachable after the coaxial check; kept as a guard
    std::ostringstream msg;
    msg << "δ_m = " << check.mobility.delta_m << ", a differential drive has δ_m = 2";
    static_cast<UrdfResult&>(check) =
        fail<UrdfResult>(UrdfStatus::not_differential_drive, model.drive.right.joint, msg.str());
  }
  return check;
}

UrdfDiffDriveCheck checkDifferentialDrive(const std::string& urdf_xml,
                                          const std::string& right_joint,
                                          const std::string& left_joint,
                                          const UrdfOptions& options) {
  return checkDifferentialDrive(wheelModelFromUrdf(urdf_xml, right_joint, left_joint, options));
}

}  // namespace diff_drive_can
