// The compiled ERG kernel (see kernel.hpp). Each function names the Python it mirrors.
#include "kernel.hpp"

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/energy.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea-derivatives.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace ergsim {

namespace {

constexpr double INF = std::numeric_limits<double>::infinity();
//: ergsim.erg.prediction.DIVERGENCE_SPEED, rad/s.
constexpr double DIVERGENCE_SPEED = 1e3;
//: np.linalg.pinv's rcond in Configuration.jacobian_pinvs and _link_repulsion.
constexpr double PINV_RCOND = 1e-9;

using Clock = std::chrono::steady_clock;
double ms_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

// std::visit over a set of lambdas, one per alternative.
template <class... Ts>
struct overloaded : Ts... {
  using Ts::operator()...;
};
template <class... Ts>
overloaded(Ts...) -> overloaded<Ts...>;

// min over joints of min(q - q_min, q_max - q), rad (JointPositionConstraint.margin, eq. 35).
double range_margin(const Vec& q, const Vec& q_min, const Vec& q_max) {
  double margin = INF;
  for (Eigen::Index j = 0; j < q.size(); ++j) margin = std::min(margin, std::min(q[j] - q_min[j], q_max[j] - q[j]));
  return margin;
}

}  // namespace

// --- obstacle clearances (ObstacleConstraint.clearances of each kind) --------------------------

void obstacle_clearances(const Obstacle& o, const Matrix3X& points, double* out, double* lam, Matrix3X* direction) {
  const Body& body = o.body;
  std::visit(overloaded{
                 [&](const Wall& w) {  // WallConstraint.clearances: d - c . p_i - r_i
                   const int count = int(body.point_radii.size());
                   for (int i = 0; i < count; ++i)
                     out[i] = w.offset - dot3(points.col(i), w.normal) - body.point_radii[i];
                 },
                 [&](const Sphere& s) {  // SphereConstraint._closest: point_segment to the centre
                   for (int i = 0; i < body.segments(); ++i) {
                     Vec3 closest;
                     const double l =
                         point_segment(points.col(body.starts[i]), points.col(body.ends[i]), s.center, closest);
                     const Vec3 v = closest - s.center;
                     out[i] = std::sqrt(dot3(v, v)) - s.radius - body.radii[i];
                     if (lam != nullptr) lam[i] = l;
                     if (direction != nullptr) direction->col(i) = v;
                   }
                 },
                 [&](const Cylinder& c) {  // CylinderConstraint._closest: segment_segment to the axis
                   for (int i = 0; i < body.segments(); ++i) {
                     double l, mu;
                     Vec3 on_link, on_axis;
                     segment_segment(points.col(body.starts[i]), points.col(body.ends[i]), c.start, c.end, l, mu,
                                     on_link, on_axis);
                     const Vec3 v = on_link - on_axis;
                     out[i] = std::sqrt(dot3(v, v)) - c.radius - body.radii[i];
                     if (lam != nullptr) lam[i] = l;
                     if (direction != nullptr) direction->col(i) = v;
                   }
                 },
                 [&](const Box& b) {  // BoxConstraint._nearest: segment_box less the capsule's radius
                   for (int i = 0; i < body.segments(); ++i) {
                     double l;
                     Vec3 unit;
                     const double distance = segment_box(points.col(body.starts[i]), points.col(body.ends[i]), b.center,
                                                         b.rotation, b.half, l, nullptr,
                                                         direction != nullptr ? &unit : nullptr);
                     out[i] = distance - body.radii[i];
                     if (lam != nullptr) lam[i] = l;
                     if (direction != nullptr) direction->col(i) = unit;
                   }
                 },
             },
             o.geometry);
}

double obstacle_clearance(const Obstacle& o, const Matrix3X& points, double* scratch) {
  obstacle_clearances(o, points, scratch);
  double least = scratch[0];
  for (int i = 1; i < o.entries(); ++i) least = std::min(least, scratch[i]);
  return least;
}

// --- construction -------------------------------------------------------------------------------

Kernel::Kernel(const KernelParameters& parameters) : parameters_(parameters) {
  pinocchio::urdf::buildModelFromXML(parameters_.urdf, model_);  // as RobotModel: pin.buildModelFromXML
  data_ = Data(model_);
  config_data_ = Data(model_);
  n_ = model_.nq;
  if (parameters_.extra_offsets.cols() != 3) throw std::invalid_argument("extra_offsets must be e x 3");
  n_points_ = n_ + 1 + int(parameters_.extra_offsets.rows());
  if (parameters_.kp.size() != n_ || parameters_.kd.size() != n_)
    throw std::invalid_argument("kp and kd must have one gain per joint");
  if (parameters_.ee_frame < 0 || parameters_.ee_frame >= int(model_.frames.size()))
    throw std::invalid_argument("ee_frame is not a frame of the model");
  if (!(parameters_.prediction_steps >= 1 && parameters_.safeguard_steps >= 1))
    throw std::invalid_argument("prediction_steps and safeguard_steps must be >= 1");
  dt_[0] = parameters_.prediction_dt;
  dt_[1] = parameters_.safeguard_dt;
  steps_[0] = parameters_.prediction_steps;
  steps_[1] = parameters_.safeguard_steps;
  for (Configuration* c : {&config_, &candidate_}) {
    c->q = Vec::Zero(n_);
    c->points = Matrix3X::Zero(3, n_points_);
    c->jacobians.assign(n_points_, Matrix3X::Zero(3, n_));
    c->gravity = Vec::Zero(n_);
  }
  step_points_ = Matrix3X::Zero(3, n_points_);
  for (Vec* v : {&tau_, &qk_, &dqk_, &ddq_, &work_n_, &work_n2_, &step_, &candidate_q_, &rep_part_, &field_att_,
                 &field_rep_})
    *v = Vec::Zero(n_);
  joint_jacobian_ = Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, n_);
  interpolated_ = Matrix3X::Zero(3, n_);
  svd_ = Eigen::JacobiSVD<Matrix3X>(3, n_, Eigen::ComputeThinU | Eigen::ComputeThinV);
  tail_.q_v = Vec::Zero(n_);
  tail_.jacobian = Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, n_);
  tail_bounds_ = Vec::Zero(2 * n_ + 2);
  allocations_ = 1;
}

void Kernel::grow(Matrix3X& m, int cols) {
  if (m.cols() < cols) {
    m.resize(3, cols);
    ++allocations_;
  }
}

void Kernel::grow(Vec& v, int size) {
  if (v.size() < size) {
    v.resize(size);
    ++allocations_;
  }
}

int Kernel::add_obstacle(const Obstacle& obstacle) {
  if (obstacle.body.point_radii.size() != n_points_)
    throw std::invalid_argument("an obstacle's body must span the robot's body points");
  obstacles_.push_back(obstacle);
  const int entries = obstacle.entries();
  grow(scratch_, entries);
  grow(scratch_lam_, entries);
  grow(scratch_amp_, entries);
  grow(directions_, entries);
  return int(obstacles_.size()) - 1;
}

void Kernel::add_constraint(const std::string& name, double kappa, bool dsm, const ConstraintParameters& parameters) {
  const auto joints = [&](const Vec& v, const char* what) {
    if (v.size() != n_) throw std::invalid_argument(name + ": " + what + " must have one entry per joint");
  };
  const auto known_obstacle = [&](int i) {
    if (i < 0 || i >= int(obstacles_.size())) throw std::invalid_argument(name + ": unknown obstacle");
  };
  const auto tail_fits = [&]() {  // the linearised tail's matrices are of bounded size
    if (n_ > MAX_TAIL_JOINTS)
      throw std::invalid_argument(name + ": the linearised tail is compiled for at most 7 joints");
  };
  std::visit(overloaded{
                 [&](const TorqueLimit& c) { joints(c.tau_max, "tau_max"); },
                 [&](const JointRange& c) {
                   joints(c.q_min, "q_min");
                   joints(c.q_max, "q_max");
                 },
                 [&](const JointSpeed& c) { joints(c.dq_max, "dq_max"); },
                 [&](const EESpeed&) {},
                 [&](const TerminalEnergy&) {},
                 [&](const TerminalClearance& c) {
                   if (c.obstacles.size() != c.bounds.size())
                     throw std::invalid_argument(name + ": one bound vector per terminal obstacle");
                   for (std::size_t k = 0; k < c.obstacles.size(); ++k) {
                     known_obstacle(c.obstacles[k]);
                     if (c.bounds[k].size() != obstacles_[c.obstacles[k]].entries())
                       throw std::invalid_argument(name + ": one bound per clearance entry");
                   }
                 },
                 [&](const TerminalJointRange& c) {
                   joints(c.q_min, "q_min");
                   joints(c.q_max, "q_max");
                 },
                 [&](const TerminalSpeed& c) {
                   joints(c.dq_max, "dq_max");
                   tail_fits();
                 },
                 [&](const TerminalTorque& c) {
                   joints(c.tau_max, "tau_max");
                   tail_fits();
                 },
                 [&](const ObstacleTerm& c) { known_obstacle(c.obstacle); },
             },
             parameters);
  constraints_.push_back({name, kappa, dsm, parameters});
  if (dsm) dsm_index_.push_back(int(constraints_.size()) - 1);
  const int m = int(dsm_index_.size());
  for (Vec* v : {&running_, &current_margins_, &candidate_margins_, &terms_scratch_}) grow(*v, m);
}

std::vector<std::string> Kernel::dsm_names() const {
  std::vector<std::string> names;
  for (int i : dsm_index_) names.push_back(constraints_[i].name);
  return names;
}

// --- configurations (RobotData.body_points, body_jacobians, gravity) ----------------------------

void Kernel::configure(Configuration& config, const Vec& q) {
  config.q = q;
  pinocchio::forwardKinematics(model_, config_data_, config.q);
  for (int i = 1; i <= n_; ++i) config.points.col(i - 1) = config_data_.oMi[i].translation();
  const auto& last = config_data_.oMi[n_];
  const Matrix& extra = parameters_.extra_offsets;
  config.points.col(n_) = last.rotation() * parameters_.ee_offset + last.translation();
  for (int e = 0; e < extra.rows(); ++e)
    config.points.col(n_ + 1 + e) = last.rotation() * extra.row(e).transpose() + last.translation();
  config.have_jacobians = false;
  config.have_gravity = false;
}

const Matrix3X& Kernel::body_points(const Vec& q) {
  configure(config_, q);
  return config_.points;
}

void Kernel::need_jacobians(Configuration& config) {
  if (config.have_jacobians) return;
  pinocchio::computeJointJacobians(model_, config_data_, config.q);
  for (int i = 1; i <= n_; ++i) {
    joint_jacobian_.setZero();
    pinocchio::getJointJacobian(model_, config_data_, i, pinocchio::LOCAL_WORLD_ALIGNED, joint_jacobian_);
    config.jacobians[i - 1] = joint_jacobian_.topRows<3>();
  }
  joint_jacobian_.setZero();
  pinocchio::getFrameJacobian(model_, config_data_, parameters_.ee_frame, pinocchio::LOCAL_WORLD_ALIGNED,
                              joint_jacobian_);
  config.jacobians[n_] = joint_jacobian_.topRows<3>();
  const Matrix& extra = parameters_.extra_offsets;
  if (extra.rows() > 0) {  // v_p = v_o + w x r, r from joint n's origin (body_jacobians)
    joint_jacobian_.setZero();
    pinocchio::getJointJacobian(model_, config_data_, n_, pinocchio::LOCAL_WORLD_ALIGNED, joint_jacobian_);
    const Mat3& rotation = config_data_.oMi[n_].rotation();
    for (int e = 0; e < extra.rows(); ++e) {
      const Vec3 offset = rotation * extra.row(e).transpose();
      Matrix3X& jacobian = config.jacobians[n_ + 1 + e];
      for (int j = 0; j < n_; ++j) {
        const Vec3 angular = joint_jacobian_.block<3, 1>(3, j);
        jacobian.col(j) = joint_jacobian_.block<3, 1>(0, j) - offset.cross(angular);
      }
    }
  }
  config.have_jacobians = true;
}

void Kernel::need_gravity(Configuration& config) {
  if (config.have_gravity) return;
  config.gravity = pinocchio::computeGeneralizedGravity(model_, config_data_, config.q);
  config.have_gravity = true;
}

// --- navigation field (NavigationField, eqs. 13-30) ---------------------------------------------

// J^+ v / max(||J^+ v||, eta) of eqs. (20), (24), (28) (ObstacleConstraint._unit_joint_direction),
// with J^+ the Moore-Penrose pseudo-inverse, singular values below 1e-9 of the largest dropped.
void Kernel::unit_joint_direction(const Matrix3X& jacobian, const Vec3& direction, double eta, Vec& out) {
  svd_.compute(jacobian);
  const auto& s = svd_.singularValues();
  const double cutoff = PINV_RCOND * s.maxCoeff();
  Vec3 projected = svd_.matrixU().transpose() * direction;
  for (int k = 0; k < 3; ++k) projected[k] = s[k] > cutoff ? projected[k] / s[k] : 0.0;
  out.noalias() = svd_.matrixV() * projected;
  const double norm = out.norm();
  out /= std::max(norm, eta);
}

// amplitude_i J_p^+ v_i / max(||J_p^+ v_i||, eta), J_p = (1 - lambda) J_a + lambda J_b
// (ObstacleConstraint._link_repulsion, eqs. 24-25, 28-29): summed over the segments into `total`.
void Kernel::link_repulsion(const Obstacle& o, Configuration& config, const double* lam, const double* amplitude,
                            const Matrix3X& directions, Vec& total) {
  need_jacobians(config);
  for (int i = 0; i < o.body.segments(); ++i) {
    if (!(amplitude[i] > 0.0)) continue;
    const double l = lam[i];
    interpolated_ = (1.0 - l) * config.jacobians[o.body.starts[i]] + l * config.jacobians[o.body.ends[i]];
    unit_joint_direction(interpolated_, directions.col(i), o.eta, work_n2_);
    total += amplitude[i] * work_n2_;
  }
}

// One obstacle's rho_rep_k, added to `total`: WallConstraint.repulsion_terms (eqs. 19-22) or a
// segment obstacle's (spheres, cylinders: eqs. 23-30; boxes).
void Kernel::obstacle_repulsion(const Obstacle& o, Configuration& config, Vec& total) {
  const int entries = o.entries();
  rep_part_.setZero();
  if (const Wall* wall = std::get_if<Wall>(&o.geometry)) {
    obstacle_clearances(o, config.points, scratch_.data());
    bool any = false;
    for (int i = 0; i < entries; ++i) {
      scratch_amp_[i] = i == 0 ? 0.0 : o.amplitude(scratch_[i]);  // the base point p_1 is left out, eq. (22)
      any = any || scratch_amp_[i] != 0.0;
    }
    if (!any) return;
    need_jacobians(config);
    const Vec3 away = -wall->normal;
    for (int i = 0; i < entries; ++i) {
      if (!(scratch_amp_[i] > 0.0)) continue;
      unit_joint_direction(config.jacobians[i], away, o.eta, work_n2_);
      rep_part_ += scratch_amp_[i] * work_n2_;
    }
  } else {
    obstacle_clearances(o, config.points, scratch_.data(), scratch_lam_.data(), &directions_);
    bool any = false;
    for (int i = 0; i < entries; ++i) {
      scratch_amp_[i] = o.amplitude(scratch_[i]);
      any = any || scratch_amp_[i] != 0.0;
    }
    if (!any) return;
    link_repulsion(o, config, scratch_lam_.data(), scratch_amp_.data(), directions_, rep_part_);
  }
  total += rep_part_;
}

// rho_rep = sum_k rho_rep_k over the constraints in order, eq. (15) (NavigationField.repulsion).
void Kernel::repulsion(Configuration& config, Vec& total) {
  total.setZero();
  for (const Constraint& constraint : constraints_) {
    std::visit(overloaded{
                   [&](const JointRange& c) {  // eq. (16), JointPositionConstraint.repulsion
                     for (int j = 0; j < n_; ++j) {
                       const double low =
                           std::max((c.zeta - std::abs(config.q[j] - c.q_min[j])) / (c.zeta - c.delta), 0.0);
                       const double high =
                           std::max((c.zeta - std::abs(config.q[j] - c.q_max[j])) / (c.zeta - c.delta), 0.0);
                       total[j] += low - high;
                     }
                   },
                   [&](const ObstacleTerm& c) { obstacle_repulsion(obstacles_[c.obstacle], config, total); },
                   [](const auto&) {},  // the other constraints have no repulsion
               },
               constraint.parameters);
  }
}

void Kernel::navigation(const Vec& q_v, const Vec& q_r, Vec& rho_att, Vec& rho_rep) {
  configure(config_, q_v);
  rho_att = q_r - q_v;  // eq. (14): (q_r - q_v) / max(||q_r - q_v||, eta)
  rho_att /= std::max(rho_att.norm(), parameters_.eta);
  repulsion(config_, rho_rep);
}

// --- the DSM (Predictor.predict + Governor.dsm, eqs. 31-43) ------------------------------------

double Kernel::gamma(const TerminalClearance& c, const Matrix3X& points) {
  // TerminalClearanceConstraint.gamma_from_points: min over obstacles and moving entries of
  // max(clearance - delta, 0)^2 / (2 b^2), J.
  double result = INF;
  for (std::size_t k = 0; k < c.obstacles.size(); ++k) {
    const Obstacle& o = obstacles_[c.obstacles[k]];
    const Vec& bound = c.bounds[k];
    obstacle_clearances(o, points, scratch_.data());
    for (int i = 0; i < o.entries(); ++i) {
      if (!(bound[i] > 0.0)) continue;
      const double slack = std::max(scratch_[i] - o.delta, 0.0);
      result = std::min(result, slack * slack / (2.0 * bound[i] * bound[i]));
    }
  }
  return result;
}

// LinearisedTail.modes: the modes of A = [[0, I], [-M^-1 K_P, -M^-1 K_D]] at q_v, M = M(q_v), the
// speed outputs of each mode's velocity part and its torque output C_tau w, C_tau = [G - K_P, -K_D]
// with G = dg/dq at q_v, and |g(q_v)|; cached for the last q_v.
bool Kernel::tail_modes(const Vec& q_v) {
  if (tail_.cached && tail_.q_v == q_v) return tail_.ok;
  TailWorkspace& t = tail_;
  t.q_v = q_v;
  t.cached = true;
  t.ok = false;
  const int n = n_;
  pinocchio::crba(model_, config_data_, q_v);  // the upper triangle of M (RobotData.mass_matrix)
  t.mass = config_data_.M.triangularView<Eigen::Upper>();
  t.mass.triangularView<Eigen::StrictlyLower>() = t.mass.transpose();
  t.mass_llt.compute(t.mass);
  if (t.mass_llt.info() != Eigen::Success) return false;
  t.a.setZero(2 * n, 2 * n);
  t.a.topRightCorner(n, n).setIdentity();
  JointMatrix gains = parameters_.kp.asDiagonal();
  t.a.bottomLeftCorner(n, n) = -t.mass_llt.solve(gains);
  gains = parameters_.kd.asDiagonal();
  t.a.bottomRightCorner(n, n) = -t.mass_llt.solve(gains);
  t.eigen.compute(t.a, true);
  if (t.eigen.info() != Eigen::Success) return false;
  const TailComplexMatrix modes = t.eigen.eigenvectors();
  t.modes_lu.compute(modes);
  pinocchio::computeJointJacobians(model_, config_data_, q_v);
  t.jacobian.setZero();
  pinocchio::getFrameJacobian(model_, config_data_, parameters_.ee_frame, pinocchio::LOCAL_WORLD_ALIGNED, t.jacobian);
  t.gravity_derivative.setZero(n, n);
  pinocchio::computeGeneralizedGravityDerivatives(model_, config_data_, q_v, t.gravity_derivative);
  t.gravity = config_data_.g.cwiseAbs();  // the derivatives' pass leaves g(q_v) in data.g
  t.outputs.resize(2 * n + 2, 2 * n);
  for (int m = 0; m < 2 * n; ++m) {
    std::complex<double> linear[3] = {0.0, 0.0, 0.0}, angular[3] = {0.0, 0.0, 0.0};
    for (int j = 0; j < n; ++j) {
      const std::complex<double> w = modes(n + j, m);
      t.outputs(j, m) = std::abs(w);
      for (int r = 0; r < 3; ++r) {
        linear[r] += t.jacobian(r, j) * w;
        angular[r] += t.jacobian(3 + r, j) * w;
      }
    }
    t.outputs(n, m) = std::sqrt(std::norm(linear[0]) + std::norm(linear[1]) + std::norm(linear[2]));
    t.outputs(n + 1, m) = std::sqrt(std::norm(angular[0]) + std::norm(angular[1]) + std::norm(angular[2]));
    for (int j = 0; j < n; ++j) {  // (C_tau w)_j = ((G - K_P) w_q)_j - k_D,j w_dq,j
      std::complex<double> torque = -parameters_.kp[j] * modes(j, m) - parameters_.kd[j] * modes(n + j, m);
      for (int i = 0; i < n; ++i) torque += t.gravity_derivative(j, i) * modes(i, m);
      t.outputs(n + 2 + j, m) = std::abs(torque);
    }
  }
  t.ok = true;
  return true;
}

bool Kernel::tail_bounds(const Vec& q_v, const Vec& q, const Vec& dq, double* out) {
  // LinearisedTail.bounds: sum_m |c_m| ||C w_m||, c = W^-1 [q - q_v, dq], plus |g(q_v)| for the torques.
  if (n_ > MAX_TAIL_JOINTS) return false;
  if (!tail_modes(q_v)) return false;
  TailWorkspace& t = tail_;
  const int n = n_;
  t.state.resize(2 * n);
  for (int j = 0; j < n; ++j) {
    t.state[j] = q[j] - q_v[j];
    t.state[n + j] = dq[j];
  }
  t.coefficients = t.modes_lu.solve(t.state);
  bool finite = true;
  for (int r = 0; r < 2 * n + 2; ++r) {
    double bound = 0.0;
    for (int m = 0; m < 2 * n; ++m) bound += t.outputs(r, m) * std::abs(t.coefficients[m]);
    if (r >= n + 2) bound += t.gravity[r - n - 2];
    out[r] = bound;
    finite = finite && std::isfinite(bound);
  }
  return finite;
}

bool Kernel::step_margin(const Constraint& c, const StepState& s, double& margin) {
  return std::visit(overloaded{
                        [&](const TorqueLimit& p) {  // eq. (34), over tau_1 ... tau_N
                          if (s.k == s.steps) return false;
                          margin = INF;
                          for (int j = 0; j < n_; ++j) margin = std::min(margin, p.tau_max[j] - std::abs(s.tau[j]));
                          return true;
                        },
                        [&](const JointRange& p) {  // eq. (35)
                          margin = range_margin(s.q, p.q_min, p.q_max);
                          return true;
                        },
                        [&](const JointSpeed& p) {  // eq. (36)
                          margin = INF;
                          for (int j = 0; j < n_; ++j) margin = std::min(margin, p.dq_max[j] - std::abs(s.dq[j]));
                          return true;
                        },
                        [&](const EESpeed& p) {  // eq. (37)
                          margin = std::min(p.linear_max - s.linear.norm(), p.angular_max - s.angular.norm());
                          return true;
                        },
                        [&](const ObstacleTerm& p) {  // eqs. (38)-(40)
                          margin = obstacle_clearance(obstacles_[p.obstacle], s.points, scratch_.data());
                          return true;
                        },
                        [](const auto&) { return false; },  // the terminal kinds: at the end of the horizon
                    },
                    c.parameters);
}

bool Kernel::current_tail_bounds(const TerminalState& s) {
  if (!tail_bounds_current_) {
    tail_bounds_ok_ = tail_bounds(s.q_v, s.q, s.dq, tail_bounds_.data());
    tail_bounds_current_ = true;
  }
  return tail_bounds_ok_;
}

bool Kernel::terminal_margin(const Constraint& c, const TerminalState& s, double& margin) {
  return std::visit(overloaded{
                        [&](const TerminalEnergy& p) {  // E_term - V, eq. (41)
                          margin = p.e_term - s.energy;
                          return true;
                        },
                        [&](const TerminalClearance& p) {  // Gamma(q_v) - V
                          configure(candidate_, s.q_v);
                          margin = gamma(p, candidate_.points) - s.energy;
                          return true;
                        },
                        [&](const TerminalJointRange& p) {  // Gamma_q(q_v) - V (joint_range_gamma)
                          double gamma_q = INF;
                          for (int j = 0; j < n_; ++j) {
                            const double slack =
                                std::max(std::min(s.q_v[j] - p.q_min[j], p.q_max[j] - s.q_v[j]), 0.0);
                            gamma_q = std::min(gamma_q, 0.5 * parameters_.kp[j] * slack * slack);
                          }
                          margin = gamma_q - s.energy;
                          return true;
                        },
                        [&](const TerminalSpeed& p) {  // the limits less the linearised tail's bounds
                          if (!current_tail_bounds(s)) {
                            margin = -INF;
                            return true;
                          }
                          margin = INF;
                          for (int j = 0; j < n_; ++j) margin = std::min(margin, p.dq_max[j] - tail_bounds_[j]);
                          margin = std::min(margin, p.linear_max - tail_bounds_[n_]);
                          margin = std::min(margin, p.angular_max - tail_bounds_[n_ + 1]);
                          return true;
                        },
                        [&](const TerminalTorque& p) {  // the torque limits less the tail's torque bounds
                          if (!current_tail_bounds(s)) {
                            margin = -INF;
                            return true;
                          }
                          margin = INF;
                          for (int j = 0; j < n_; ++j) margin = std::min(margin, p.tau_max[j] - tail_bounds_[n_ + 2 + j]);
                          return true;
                        },
                        [](const auto&) { return false; },
                    },
                    c.parameters);
}

DsmResult Kernel::dsm(const Vec& q, const Vec& dq, const Vec& q_v, bool safeguard, bool stop_at_zero, double* terms,
                      Trajectory* trajectory) {
  const int which = safeguard ? 1 : 0;
  const double dt = dt_[which];
  const int steps = steps_[which];
  const int m = n_dsm();
  const Vec& kp = parameters_.kp;
  const Vec& kd = parameters_.kd;
  const Vec3& ee_offset = parameters_.ee_offset;
  const Matrix& extra = parameters_.extra_offsets;
  for (int d = 0; d < m; ++d) running_[d] = INF;
  qk_ = q;
  dqk_ = dq;
  double top_speed = 0.0;
  bool finite = true;
  DsmResult result;
  if (trajectory != nullptr) {
    trajectory->q.row(0) = q.transpose();
    trajectory->dq.row(0) = dq.transpose();
  }
  for (int k = 0; k <= steps; ++k) {
    // tau_{k+1} = K_P (q_v - q_k) - K_D dq_k + g(q_k), eq. (32); the last state only needs its
    // kinematics (the previous tau is passed, as Predictor.predict does).
    if (k < steps) {
      const Vec& g = pinocchio::computeGeneralizedGravity(model_, data_, qk_);
      tau_ = kp.cwiseProduct(q_v - qk_) - kd.cwiseProduct(dqk_) + g;
    }
    pinocchio::aba(model_, data_, qk_, dqk_, tau_, pinocchio::Convention::WORLD);
    if (k < steps) ddq_ = data_.ddq;
    for (int j = 0; j < n_; ++j) {
      top_speed = std::max(top_speed, std::abs(dqk_[j]));
      finite = finite && std::isfinite(qk_[j]) && (k == steps || std::isfinite(tau_[j]));
    }
    // The body points of state k and the end-effector twist [v_e, w_e] (ov: at the world origin).
    for (int i = 1; i <= n_; ++i) step_points_.col(i - 1) = data_.oMi[i].translation();
    const auto& last = data_.oMi[n_];
    step_points_.col(n_) = last.rotation() * ee_offset + last.translation();
    for (int e = 0; e < extra.rows(); ++e)
      step_points_.col(n_ + 1 + e) = last.rotation() * extra.row(e).transpose() + last.translation();
    const Vec3 angular = data_.ov[n_].angular();
    const Vec3 linear = data_.ov[n_].linear() + angular.cross(Vec3(step_points_.col(n_)));
    if (trajectory != nullptr) {
      if (k < steps) trajectory->tau.row(k) = tau_.transpose();
      for (int i = 0; i < n_points_; ++i) trajectory->points.block<1, 3>(k, 3 * i) = step_points_.col(i).transpose();
      trajectory->ee_twist.block<1, 3>(k, 0) = linear.transpose();
      trajectory->ee_twist.block<1, 3>(k, 3) = angular.transpose();
    }
    // Each DSM constraint's running least margin over the horizon, eqs. (34)-(40).
    const StepState state{k, steps, qk_, dqk_, tau_, step_points_, linear, angular};
    bool crossed = false;
    for (int d = 0; d < m; ++d) {
      double margin;
      if (!step_margin(constraints_[dsm_index_[d]], state, margin)) continue;
      running_[d] = std::min(running_[d], margin);
      crossed = crossed || !(running_[d] > 0.0);
    }
    if (stop_at_zero && (crossed || !finite || !(top_speed < DIVERGENCE_SPEED))) {
      result.stopped = true;
      result.valid = finite && top_speed < DIVERGENCE_SPEED;
      for (int d = 0; d < m; ++d) terms[d] = constraints_[dsm_index_[d]].kappa * running_[d];
      result.delta = 0.0;
      return result;
    }
    if (k == steps) break;
    // Symplectic Euler, eq. (32).
    dqk_ = ddq_ * dt + dqk_;
    qk_ = dqk_ * dt + qk_;
    if (trajectory != nullptr) {
      trajectory->q.row(k + 1) = qk_.transpose();
      trajectory->dq.row(k + 1) = dqk_.transpose();
    }
  }
  result.valid = finite && top_speed < DIVERGENCE_SPEED;
  if (trajectory != nullptr) trajectory->valid = result.valid;
  if (!result.valid) {  // Governor.dsm: a diverged prediction gives Delta = 0 and -inf terms
    for (int d = 0; d < m; ++d) terms[d] = -INF;
    if (trajectory != nullptr) trajectory->terminal_energy = INF;
    result.delta = 0.0;
    return result;
  }
  // V(q_N, dq_N, q_v) of eq. (42)
  const double kinetic = pinocchio::computeKineticEnergy(model_, data_, qk_, dqk_);
  work_n_ = q_v - qk_;
  double potential = 0.0;
  for (int j = 0; j < n_; ++j) potential += (0.5 * work_n_[j]) * (kp[j] * work_n_[j]);
  const double energy = kinetic + potential;
  if (trajectory != nullptr) trajectory->terminal_energy = energy;
  const TerminalState terminal{q_v, qk_, dqk_, energy};
  tail_bounds_current_ = false;
  double lowest = INF;
  for (int d = 0; d < m; ++d) {
    const Constraint& constraint = constraints_[dsm_index_[d]];
    double margin;
    if (terminal_margin(constraint, terminal, margin)) running_[d] = margin;
    terms[d] = constraint.kappa * running_[d];
    lowest = d == 0 ? terms[d] : std::min(lowest, terms[d]);
  }
  result.delta = lowest > 0.0 ? lowest : 0.0;  // eq. (43)
  return result;
}

Trajectory Kernel::make_trajectory(bool safeguard) const {
  const int steps = steps_[safeguard ? 1 : 0];
  Trajectory t;
  t.q = Matrix::Zero(steps + 1, n_);
  t.dq = Matrix::Zero(steps + 1, n_);
  t.tau = Matrix::Zero(steps, n_);
  t.points = Matrix::Zero(steps + 1, 3 * n_points_);
  t.ee_twist = Matrix::Zero(steps + 1, 6);
  return t;
}

// --- steady state and the governor's update (Governor.update, _full_step, _safeguard) ------------

double Kernel::steady_state_margin(const Constraint& c, Configuration& config) {
  const auto at_rest_torque = [&](const Vec& tau_max) {  // at rest the controller commands tau = g(q_v)
    need_gravity(config);
    double margin = INF;
    for (int j = 0; j < n_; ++j) margin = std::min(margin, tau_max[j] - std::abs(config.gravity[j]));
    return margin;
  };
  return std::visit(overloaded{
                        [&](const TorqueLimit& p) { return at_rest_torque(p.tau_max); },
                        [&](const JointRange& p) { return range_margin(config.q, p.q_min, p.q_max) - p.delta; },
                        [&](const JointSpeed& p) { return p.dq_max.minCoeff(); },
                        [&](const EESpeed& p) { return std::min(p.linear_max, p.angular_max); },
                        [&](const TerminalEnergy& p) { return p.e_term; },
                        [&](const TerminalClearance&) { return INF; },
                        [&](const TerminalJointRange&) { return INF; },
                        [&](const TerminalSpeed& p) {
                          return std::min(p.dq_max.minCoeff(), std::min(p.linear_max, p.angular_max));
                        },
                        [&](const TerminalTorque& p) { return at_rest_torque(p.tau_max); },
                        [&](const ObstacleTerm& p) {
                          const Obstacle& o = obstacles_[p.obstacle];
                          return obstacle_clearance(o, config.points, scratch_.data()) - o.delta;
                        },
                    },
                    c.parameters);
}

void Kernel::steady_state_margins(const Vec& q_v, double* out) {
  configure(config_, q_v);
  for (int d = 0; d < n_dsm(); ++d) out[d] = steady_state_margin(constraints_[dsm_index_[d]], config_);
}

bool Kernel::field_points_on(Configuration& config, const Vec& q_r, const Vec& step) {
  // rho(q_v+) . step >= 0 (Governor._field_points_on)
  field_att_ = q_r - config.q;
  field_att_ /= std::max(field_att_.norm(), parameters_.eta);
  repulsion(config, field_rep_);
  field_att_ += field_rep_;
  return field_att_.dot(step) >= 0.0;
}

void Kernel::full_step(const Vec& q_v, const Vec& q_r, double delta, const Vec& rho_rep, Vec& step, bool& lands) {
  // T_s Delta rho, the attraction part capped at q_r - q_v (navigation.field_step), and whether
  // that part reaches q_r (navigation.lands_on_target).
  work_n_ = q_r - q_v;
  const double distance = work_n_.norm();
  const double reach = parameters_.period * delta;
  const double ratio = reach / std::max(distance, parameters_.eta);
  if (distance > 0.0)
    work_n_ *= std::min(1.0, ratio);
  else
    work_n_ *= 0.0;
  lands = distance == 0.0 || ratio >= 1.0;
  step = work_n_ + reach * rho_rep;
}

void Kernel::candidate(const Vec& q_v, const Vec& q_r, const Vec& step, double fraction, bool lands, double reach,
                       const Vec& rho_rep, Vec& out) {
  if (lands && fraction == 1.0)
    out = q_r + reach * rho_rep;
  else
    out = q_v + fraction * step;
}

double Kernel::safeguard(const Vec& q, const Vec& dq, const Vec& q_v, const Vec& q_r, const Vec& step, bool lands,
                         double reach, const Vec& rho_rep, int& predictions) {
  // The largest fraction in {1, 1/2, 1/4, ...} of `step` that keeps q_v admissible
  // (Governor._safeguard): steady state with delta, the field still pointing on, Delta > 0 from
  // the current state at the safeguard's step. `config_` holds q_v; an accepted candidate is left
  // in `candidate_q_`.
  const int m = n_dsm();
  for (int d = 0; d < m; ++d) current_margins_[d] = steady_state_margin(constraints_[dsm_index_[d]], config_);
  predictions = 0;
  const int max_halvings = parameters_.max_halvings;
  const double smallest = std::pow(0.5, max_halvings);
  candidate_q_ = q_v + smallest * step;
  configure(candidate_, candidate_q_);
  if (!field_points_on(candidate_, q_r, step)) return 0.0;
  double fraction = 1.0;
  for (int h = 0; h <= max_halvings; ++h) {
    candidate(q_v, q_r, step, fraction, lands, reach, rho_rep, candidate_q_);
    configure(candidate_, candidate_q_);
    bool admissible = true;
    for (int d = 0; d < m && admissible; ++d) {
      const double margin = steady_state_margin(constraints_[dsm_index_[d]], candidate_);
      admissible = margin >= 0.0 || margin >= current_margins_[d];
    }
    if (admissible && field_points_on(candidate_, q_r, step)) {
      ++predictions;
      // The rollout stops at the first step where a margin is <= 0: Delta is then 0 (exact).
      const DsmResult result = dsm(q, dq, candidate_q_, true, true, terms_scratch_.data());
      if (result.delta > 0.0) return fraction;
    }
    fraction *= 0.5;
  }
  return 0.0;
}

Kernel::TickResult Kernel::tick(const Vec& q, const Vec& dq, const Vec& q_v, const Vec& q_r, Vec& q_v_out,
                                double* terms, Vec& rho_att, Vec& rho_rep, TickTimes& times) {
  const auto start = Clock::now();
  navigation(q_v, q_r, rho_att, rho_rep);
  const auto after_nf = Clock::now();
  const DsmResult main = dsm(q, dq, q_v, false, false, terms);
  const auto after_dsm = Clock::now();
  TickResult result{main.delta, 0.0, 1, main.valid};
  q_v_out = q_v;
  if (main.delta > 0.0) {
    bool lands = false;
    full_step(q_v, q_r, main.delta, rho_rep, step_, lands);
    const double reach = parameters_.period * main.delta;
    const bool zero = (step_.array() == 0.0).all();
    if (!parameters_.safeguarded || zero) {
      result.fraction = 1.0;
      candidate(q_v, q_r, step_, 1.0, lands, reach, rho_rep, q_v_out);
    } else {
      int extra = 0;
      result.fraction = safeguard(q, dq, q_v, q_r, step_, lands, reach, rho_rep, extra);
      result.predictions += extra;
      if (result.fraction > 0.0) q_v_out = candidate_q_;
    }
  }
  const auto end = Clock::now();
  times.nf = ms_between(start, after_nf);
  times.prediction = ms_between(after_nf, after_dsm);  // the margins are fused into the rollout
  times.margins = 0.0;
  times.dsm = ms_between(after_nf, after_dsm);
  times.safeguard = ms_between(after_dsm, end);
  times.total = ms_between(start, end);
  return result;
}

double Kernel::bare_rollout(const Vec& q, const Vec& dq, const Vec& q_v, int steps, double dt) {
  // The machine's floor: `steps` symplectic-Euler steps of bare Pinocchio calls (gravity + aba).
  qk_ = q;
  dqk_ = dq;
  const Vec& kp = parameters_.kp;
  const Vec& kd = parameters_.kd;
  const auto start = Clock::now();
  for (int k = 0; k < steps; ++k) {
    const Vec& g = pinocchio::computeGeneralizedGravity(model_, data_, qk_);
    tau_ = kp.cwiseProduct(q_v - qk_) - kd.cwiseProduct(dqk_) + g;
    pinocchio::aba(model_, data_, qk_, dqk_, tau_, pinocchio::Convention::WORLD);
    dqk_ = data_.ddq * dt + dqk_;
    qk_ = dqk_ * dt + qk_;
  }
  return ms_between(start, Clock::now());
}

}  // namespace ergsim
