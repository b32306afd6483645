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
#include <cstring>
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
  for (Configuration* c : {&config_, &candidate_, &rollout_.terminal, &speculative_rollout_.terminal}) {
    c->q = Vec::Zero(n_);
    c->points = Matrix3X::Zero(3, n_points_);
    c->jacobians.assign(n_points_, Matrix3X::Zero(3, n_));
    c->gravity = Vec::Zero(n_);
  }
  for (Vec* v : {&work_n_, &work_n2_, &step_, &candidate_q_, &rep_part_, &field_att_, &field_rep_, &speculative_q_,
                 &speculative_dq_, &speculative_q_v_})
    *v = Vec::Zero(n_);
  joint_jacobian_ = Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, n_);
  interpolated_ = Matrix3X::Zero(3, n_);
  svd_ = Eigen::JacobiSVD<Matrix3X>(3, n_, Eigen::ComputeThinU | Eigen::ComputeThinV);
  allocate(rollout_);
  allocate(speculative_rollout_);
  speculative_rollout_.cancel = &speculative_cancel_;
  allocations_ = 1;
  // The speculative acceptance rollout's thread, for the kernel's life (none is made per tick).
  if (parameters_.safeguarded && parameters_.speculative_safeguard)
    worker_ = std::thread(&Kernel::speculation_worker, this);
}

Kernel::~Kernel() {
  if (!worker_.joinable()) return;
  if (::getpid() != owner_pid_) {  // a fork()ed child: the thread is the parent's; never join it
    new std::thread(std::move(worker_));  // left undestroyed on purpose (its destructor would terminate)
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_one();
  worker_.join();
}

void Kernel::allocate(RolloutWorkspace& w) {
  w.data = Data(model_);
  w.config_data = Data(model_);
  w.points = Matrix3X::Zero(3, n_points_);
  for (Vec* v : {&w.q, &w.dq, &w.ddq, &w.tau, &w.offset}) *v = Vec::Zero(n_);
  w.tail.q_v = Vec::Zero(n_);
  w.tail.jacobian = Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, n_);
  w.tail_bounds = Vec::Zero(2 * n_ + 2);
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
  grow(rollout_.clearances, entries);
  grow(speculative_rollout_.clearances, entries);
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
  for (Vec* v : {&rollout_.running, &speculative_rollout_.running, &current_margins_, &candidate_margins_,
                 &terms_scratch_, &speculative_terms_})
    grow(*v, m);
}

std::vector<std::string> Kernel::dsm_names() const {
  std::vector<std::string> names;
  for (int i : dsm_index_) names.push_back(constraints_[i].name);
  return names;
}

// --- configurations (RobotData.body_points, body_jacobians, gravity) ----------------------------

void Kernel::configure(Configuration& config, const Vec& q, Data& data) {
  config.q = q;
  pinocchio::forwardKinematics(model_, data, config.q);
  for (int i = 1; i <= n_; ++i) config.points.col(i - 1) = data.oMi[i].translation();
  const auto& last = data.oMi[n_];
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

double Kernel::gamma(const TerminalClearance& c, const Matrix3X& points, double* clearances) {
  // TerminalClearanceConstraint.gamma_from_points: min over obstacles and moving entries of
  // max(clearance - delta, 0)^2 / (2 b^2), J.
  double result = INF;
  for (std::size_t k = 0; k < c.obstacles.size(); ++k) {
    const Obstacle& o = obstacles_[c.obstacles[k]];
    const Vec& bound = c.bounds[k];
    obstacle_clearances(o, points, clearances);
    for (int i = 0; i < o.entries(); ++i) {
      if (!(bound[i] > 0.0)) continue;
      const double slack = std::max(clearances[i] - o.delta, 0.0);
      result = std::min(result, slack * slack / (2.0 * bound[i] * bound[i]));
    }
  }
  return result;
}

// LinearisedTail.modes: the modes of A = [[0, I], [-M^-1 K_P, -M^-1 K_D]] at q_v, M = M(q_v), the
// speed outputs of each mode's velocity part and its torque output C_tau w, C_tau = [G - K_P, -K_D]
// with G = dg/dq at q_v, and |g(q_v)|; cached for the last q_v.
bool Kernel::tail_modes(RolloutWorkspace& w, const Vec& q_v) {
  TailWorkspace& t = w.tail;
  if (t.cached && t.q_v == q_v) return t.ok;
  Data& config_data = w.config_data;
  t.q_v = q_v;
  t.cached = true;
  t.ok = false;
  const int n = n_;
  pinocchio::crba(model_, config_data, q_v);  // the upper triangle of M (RobotData.mass_matrix)
  t.mass = config_data.M.triangularView<Eigen::Upper>();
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
  pinocchio::computeJointJacobians(model_, config_data, q_v);
  t.jacobian.setZero();
  pinocchio::getFrameJacobian(model_, config_data, parameters_.ee_frame, pinocchio::LOCAL_WORLD_ALIGNED, t.jacobian);
  t.gravity_derivative.setZero(n, n);
  pinocchio::computeGeneralizedGravityDerivatives(model_, config_data, q_v, t.gravity_derivative);
  t.gravity = config_data.g.cwiseAbs();  // the derivatives' pass leaves g(q_v) in data.g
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
  return tail_bounds(rollout_, q_v, q, dq, out);
}

bool Kernel::tail_bounds(RolloutWorkspace& w, const Vec& q_v, const Vec& q, const Vec& dq, double* out) {
  // LinearisedTail.bounds: sum_m |c_m| ||C w_m||, c = W^-1 [q - q_v, dq], plus |g(q_v)| for the torques.
  if (n_ > MAX_TAIL_JOINTS) return false;
  if (!tail_modes(w, q_v)) return false;
  TailWorkspace& t = w.tail;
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

bool Kernel::step_margin(RolloutWorkspace& w, const Constraint& c, const StepState& s, double& margin) {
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
                          margin = obstacle_clearance(obstacles_[p.obstacle], s.points, w.clearances.data());
                          return true;
                        },
                        [](const auto&) { return false; },  // the terminal kinds: at the end of the horizon
                    },
                    c.parameters);
}

bool Kernel::current_tail_bounds(RolloutWorkspace& w, const TerminalState& s) {
  if (!w.tail_bounds_current) {
    w.tail_bounds_ok = tail_bounds(w, s.q_v, s.q, s.dq, w.tail_bounds.data());
    w.tail_bounds_current = true;
  }
  return w.tail_bounds_ok;
}

bool Kernel::terminal_margin(RolloutWorkspace& w, const Constraint& c, const TerminalState& s, double& margin) {
  return std::visit(overloaded{
                        [&](const TerminalEnergy& p) {  // E_term - V, eq. (41)
                          margin = p.e_term - s.energy;
                          return true;
                        },
                        [&](const TerminalClearance& p) {  // Gamma(q_v) - V
                          configure(w.terminal, s.q_v, w.config_data);
                          margin = gamma(p, w.terminal.points, w.clearances.data()) - s.energy;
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
                          if (!current_tail_bounds(w, s)) {
                            margin = -INF;
                            return true;
                          }
                          margin = INF;
                          for (int j = 0; j < n_; ++j) margin = std::min(margin, p.dq_max[j] - w.tail_bounds[j]);
                          margin = std::min(margin, p.linear_max - w.tail_bounds[n_]);
                          margin = std::min(margin, p.angular_max - w.tail_bounds[n_ + 1]);
                          return true;
                        },
                        [&](const TerminalTorque& p) {  // the torque limits less the tail's torque bounds
                          if (!current_tail_bounds(w, s)) {
                            margin = -INF;
                            return true;
                          }
                          margin = INF;
                          for (int j = 0; j < n_; ++j) margin = std::min(margin, p.tau_max[j] - w.tail_bounds[n_ + 2 + j]);
                          return true;
                        },
                        [](const auto&) { return false; },
                    },
                    c.parameters);
}

DsmResult Kernel::dsm(const Vec& q, const Vec& dq, const Vec& q_v, bool safeguard, bool stop_at_zero, double* terms,
                      Trajectory* trajectory) {
  return dsm(rollout_, q, dq, q_v, safeguard, stop_at_zero, terms, trajectory);
}

DsmResult Kernel::dsm(RolloutWorkspace& w, const Vec& q, const Vec& dq, const Vec& q_v, bool safeguard,
                      bool stop_at_zero, double* terms, Trajectory* trajectory) {
  const int which = safeguard ? 1 : 0;
  const double dt = dt_[which];
  const int steps = steps_[which];
  const int m = n_dsm();
  const Vec& kp = parameters_.kp;
  const Vec& kd = parameters_.kd;
  const Vec3& ee_offset = parameters_.ee_offset;
  const Matrix& extra = parameters_.extra_offsets;
  for (int d = 0; d < m; ++d) w.running[d] = INF;
  w.q = q;
  w.dq = dq;
  double top_speed = 0.0;
  bool finite = true;
  DsmResult result;
  if (trajectory != nullptr) {
    trajectory->q.row(0) = q.transpose();
    trajectory->dq.row(0) = dq.transpose();
  }
  for (int k = 0; k <= steps; ++k) {
    if (w.cancel != nullptr && w.cancel->load(std::memory_order_relaxed)) {  // its result will not be used
      result.stopped = true;
      return result;
    }
    // tau_{k+1} = K_P (q_v - q_k) - K_D dq_k + g(q_k), eq. (32); the last state only needs its
    // kinematics (the previous tau is passed, as Predictor.predict does).
    if (k < steps) {
      const Vec& g = pinocchio::computeGeneralizedGravity(model_, w.data, w.q);
      w.tau = kp.cwiseProduct(q_v - w.q) - kd.cwiseProduct(w.dq) + g;
    }
    pinocchio::aba(model_, w.data, w.q, w.dq, w.tau, pinocchio::Convention::WORLD);
    if (k < steps) w.ddq = w.data.ddq;
    for (int j = 0; j < n_; ++j) {
      top_speed = std::max(top_speed, std::abs(w.dq[j]));
      finite = finite && std::isfinite(w.q[j]) && (k == steps || std::isfinite(w.tau[j]));
    }
    // The body points of state k and the end-effector twist [v_e, w_e] (ov: at the world origin).
    for (int i = 1; i <= n_; ++i) w.points.col(i - 1) = w.data.oMi[i].translation();
    const auto& last = w.data.oMi[n_];
    w.points.col(n_) = last.rotation() * ee_offset + last.translation();
    for (int e = 0; e < extra.rows(); ++e)
      w.points.col(n_ + 1 + e) = last.rotation() * extra.row(e).transpose() + last.translation();
    const Vec3 angular = w.data.ov[n_].angular();
    const Vec3 linear = w.data.ov[n_].linear() + angular.cross(Vec3(w.points.col(n_)));
    if (trajectory != nullptr) {
      if (k < steps) trajectory->tau.row(k) = w.tau.transpose();
      for (int i = 0; i < n_points_; ++i) trajectory->points.block<1, 3>(k, 3 * i) = w.points.col(i).transpose();
      trajectory->ee_twist.block<1, 3>(k, 0) = linear.transpose();
      trajectory->ee_twist.block<1, 3>(k, 3) = angular.transpose();
    }
    // Each DSM constraint's running least margin over the horizon, eqs. (34)-(40).
    const StepState state{k, steps, w.q, w.dq, w.tau, w.points, linear, angular};
    bool crossed = false;
    for (int d = 0; d < m; ++d) {
      double margin;
      if (!step_margin(w, constraints_[dsm_index_[d]], state, margin)) continue;
      w.running[d] = std::min(w.running[d], margin);
      crossed = crossed || !(w.running[d] > 0.0);
    }
    if (stop_at_zero && (crossed || !finite || !(top_speed < DIVERGENCE_SPEED))) {
      result.stopped = true;
      result.valid = finite && top_speed < DIVERGENCE_SPEED;
      for (int d = 0; d < m; ++d) terms[d] = constraints_[dsm_index_[d]].kappa * w.running[d];
      result.delta = 0.0;
      return result;
    }
    if (k == steps) break;
    // Symplectic Euler, eq. (32).
    w.dq = w.ddq * dt + w.dq;
    w.q = w.dq * dt + w.q;
    if (trajectory != nullptr) {
      trajectory->q.row(k + 1) = w.q.transpose();
      trajectory->dq.row(k + 1) = w.dq.transpose();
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
  const double kinetic = pinocchio::computeKineticEnergy(model_, w.data, w.q, w.dq);
  w.offset = q_v - w.q;
  double potential = 0.0;
  for (int j = 0; j < n_; ++j) potential += (0.5 * w.offset[j]) * (kp[j] * w.offset[j]);
  const double energy = kinetic + potential;
  if (trajectory != nullptr) trajectory->terminal_energy = energy;
  const TerminalState terminal{q_v, w.q, w.dq, energy};
  w.tail_bounds_current = false;
  double lowest = INF;
  for (int d = 0; d < m; ++d) {
    const Constraint& constraint = constraints_[dsm_index_[d]];
    double margin;
    if (terminal_margin(w, constraint, terminal, margin)) w.running[d] = margin;
    terms[d] = constraint.kappa * w.running[d];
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
      if (acceptance_rollout(q, dq).delta > 0.0) return fraction;
    }
    fraction *= 0.5;
  }
  return 0.0;
}

DsmResult Kernel::acceptance_rollout(const Vec& q, const Vec& dq) {
  // The rollout stops at the first step where a margin is <= 0: Delta is then 0 (exact).
  DsmResult result;
  if (take_speculation(result, terms_scratch_.data())) return result;
  return dsm(rollout_, q, dq, candidate_q_, true, true, terms_scratch_.data(), nullptr);
}

// --- the speculative acceptance rollout (issue 23) -----------------------------------------------
//
// When rho_rep = 0 at q_v, the safeguard's first candidate, if the full step lands on q_r, is
// q_r + (T_s Delta) rho_rep = q_r whatever Delta is (candidate()). Its acceptance rollout, from
// the same (q, dq), can then start on the worker thread right after the navigation field, while
// the main prediction runs. The safeguard takes the result for its first acceptance rollout
// only if that rollout's candidate is bitwise q_r (the same inputs, the same operations: the same
// result); otherwise it is discarded. Either way the tick returns the sequential kernel's values.

void Kernel::start_speculation(const Vec& q, const Vec& dq, const Vec& q_r) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    speculative_q_ = q;  // sizes preallocated: no allocation
    speculative_dq_ = dq;
    speculative_q_v_ = q_r;
    speculative_cancel_.store(false, std::memory_order_relaxed);
    speculative_done_.store(false, std::memory_order_relaxed);
    state_ = SpeculationState::requested;
  }
  speculation_open_ = true;
  wake_.notify_one();
}

bool Kernel::take_speculation(DsmResult& result, double* terms) {
  if (!speculation_open_) return false;
  const bool same = candidate_q_.size() == speculative_q_v_.size() &&
                    std::memcmp(candidate_q_.data(), speculative_q_v_.data(), sizeof(double) * n_) == 0;
  if (!same) {  // another candidate is tested first: the speculation cannot serve this tick
    discard_speculation();
    return false;
  }
  speculation_open_ = false;
  std::unique_lock<std::mutex> lock(mutex_);
  if (state_ == SpeculationState::requested) {  // the worker has not begun: run it here instead
    state_ = SpeculationState::idle;
    ++speculative_unstarted_;
    return false;
  }
  wait_for_speculation(lock);
  state_ = SpeculationState::idle;
  if (speculative_failed_) return false;  // rerun here, where its exception reaches the caller
  result = speculative_result_;
  for (int d = 0; d < n_dsm(); ++d) terms[d] = speculative_terms_[d];
  ++speculative_used_;
  return true;
}

void Kernel::discard_speculation() {
  if (!speculation_open_) return;
  speculation_open_ = false;
  ++speculative_discarded_;
  std::unique_lock<std::mutex> lock(mutex_);
  if (state_ == SpeculationState::requested) {
    state_ = SpeculationState::idle;
    return;
  }
  speculative_cancel_.store(true, std::memory_order_relaxed);
  // Waited for: the rollout reads the obstacles, which the caller may move once the tick returns.
  wait_for_speculation(lock);
  state_ = SpeculationState::idle;
}

void Kernel::wait_for_speculation(std::unique_lock<std::mutex>& lock) {
  if (state_ == SpeculationState::done) return;
  lock.unlock();
  const auto until = Clock::now() + std::chrono::microseconds(2000);
  while (!speculative_done_.load(std::memory_order_acquire) && Clock::now() < until) std::this_thread::yield();
  lock.lock();
  finished_.wait(lock, [&] { return state_ == SpeculationState::done; });
}

void Kernel::speculation_worker() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    wake_.wait(lock, [&] { return stop_ || state_ == SpeculationState::requested; });
    if (stop_) return;
    state_ = SpeculationState::running;
    lock.unlock();
    bool failed = false;
    try {
      speculative_result_ = dsm(speculative_rollout_, speculative_q_, speculative_dq_, speculative_q_v_, true, true,
                                speculative_terms_.data(), nullptr);
    } catch (...) {
      failed = true;
    }
    lock.lock();
    speculative_failed_ = failed;
    state_ = SpeculationState::done;
    speculative_done_.store(true, std::memory_order_release);
    finished_.notify_one();
  }
}

Kernel::TickResult Kernel::tick(const Vec& q, const Vec& dq, const Vec& q_v, const Vec& q_r, Vec& q_v_out,
                                double* terms, Vec& rho_att, Vec& rho_rep, TickTimes& times) {
  const auto start = Clock::now();
  navigation(q_v, q_r, rho_att, rho_rep);
  const auto after_nf = Clock::now();
  // With rho_rep = 0 the full step's candidate is q_r whatever Delta is: its acceptance rollout
  // runs on the worker thread during the main prediction (see start_speculation).
  // Whatever ends the tick (an exception too) ends the speculation: no rollout outlives its tick.
  struct EndSpeculation {
    Kernel& kernel;
    ~EndSpeculation() { kernel.discard_speculation(); }
  } end_speculation{*this};
  // Not when q_v = q_r: then the full step is 0 and no candidate is tested (when to speculate
  // only decides the time, never the result).
  if (speculating() && parameters_.safeguarded && q.size() == n_ && dq.size() == n_ && q_r.size() == n_ &&
      (rho_rep.array() == 0.0).all() && !(q_r.array() == q_v.array()).all())
    start_speculation(q, dq, q_r);
  const DsmResult main = dsm(rollout_, q, dq, q_v, false, false, terms, nullptr);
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
  discard_speculation();  // if unused (cancelled, waited for), before the tick's time is taken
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
  RolloutWorkspace& w = rollout_;
  w.q = q;
  w.dq = dq;
  const Vec& kp = parameters_.kp;
  const Vec& kd = parameters_.kd;
  const auto start = Clock::now();
  for (int k = 0; k < steps; ++k) {
    const Vec& g = pinocchio::computeGeneralizedGravity(model_, w.data, w.q);
    w.tau = kp.cwiseProduct(q_v - w.q) - kd.cwiseProduct(w.dq) + g;
    pinocchio::aba(model_, w.data, w.q, w.dq, w.tau, pinocchio::Convention::WORLD);
    w.dq = w.data.ddq * dt + w.dq;
    w.q = w.dq * dt + w.q;
  }
  return ms_between(start, Clock::now());
}

}  // namespace ergsim
