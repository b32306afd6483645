// The compiled ERG kernel: the same method as ergsim/erg/ (governor.py, navigation.py,
// prediction.py, constraints/, the obstacle kinds of ergsim/obstacles/), with the same names and
// the paper's equation numbers. The Python classes are the reference and explain the method; this
// file mirrors them operation by operation, so that both agree to rounding.
//
// Each constraint kind and each obstacle geometry is one struct with named fields (the Python
// class's attributes); a constraint holds one of them in a std::variant and every per-kind
// computation (repulsion, margin over the horizon, terminal margin, steady state) is a std::visit.
//
// Real time: every buffer a tick uses is allocated when the kernel is built (or when an obstacle
// or constraint is added); `workspace_allocations()` counts the (re)allocations of those buffers,
// and a tick after the first never adds to it (tests/erg/test_native.py). The linearised tail of
// the speed terminal set uses Eigen matrices of bounded size (at most 2 x 7 states), which live
// on the stack: no heap allocation either.
//
// A rollout writes only its RolloutWorkspace (its Pinocchio data, its states, its running margins,
// its linearised tail), so two rollouts can run at once on two workspaces. The safeguard's
// acceptance rollout of q_r runs on a second workspace, on a worker thread the kernel starts when
// it is built, while the main prediction runs (`speculative_safeguard`, see Kernel::tick); the
// results are bitwise those of the sequential kernel (tests/erg/test_speculative.py).
#pragma once

#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <atomic>
#include <complex>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <string>
#include <thread>
#include <unistd.h>
#include <variant>
#include <vector>

#include "geometry.hpp"

namespace ergsim {

using Vec = Eigen::VectorXd;
using Matrix = Eigen::MatrixXd;
using Matrix3X = Eigen::Matrix<double, 3, Eigen::Dynamic>;
using Model = pinocchio::Model;
using Data = pinocchio::Data;

// ergsim.robot.body.Body: capsules around segments between body points.
struct Body {
  std::vector<int> starts, ends;
  Vec radii;        // per segment, m
  Vec point_radii;  // per body point, m
  int segments() const { return int(starts.size()); }
};

// --- obstacle geometries (the kinds of ergsim/obstacles/) ----------------------------------------

struct Wall {  // WallConstraint: c . p <= d
  Vec3 normal = Vec3::UnitZ();  // c^w, unit, into the forbidden side
  double offset = 0.0;          // d^w, m
};
struct Sphere {  // SphereConstraint
  Vec3 center = Vec3::Zero();  // m
  double radius = 0.0;         // m
};
struct Cylinder {  // CylinderConstraint: the axis c0 -> c1
  Vec3 start = Vec3::Zero(), end = Vec3::Zero();  // m
  double radius = 0.0;                            // m
};
struct Box {  // BoxConstraint
  Vec3 center = Vec3::Zero();        // m
  Mat3 rotation = Mat3::Identity();  // its axes as columns
  Vec3 half = Vec3::Zero();          // half edge lengths, m
};
using Geometry = std::variant<Wall, Sphere, Cylinder, Box>;

// An ObstacleConstraint: an InfluenceConstraint with delta, zeta, eta, the body it is kept off and
// its kind's geometry.
struct Obstacle {
  double kappa, delta, zeta, eta;
  Body body;
  Geometry geometry;
  bool per_point() const { return std::holds_alternative<Wall>(geometry); }
  int entries() const { return per_point() ? int(body.point_radii.size()) : body.segments(); }
  // max((zeta - distance) / (zeta - delta), 0), eqs. (16), (21), (25), (29).
  double amplitude(double distance) const { return std::max((zeta - distance) / (zeta - delta), 0.0); }
};

// Signed clearances (m) of an obstacle's body at points (3 x P): one per point (walls) or per
// segment (the others), written to `out` (size entries()). `lam` (if given) receives each
// segment's lambda and `direction` the offset v_i (sphere, cylinder) or the unit direction
// from the box (box), 3 x m.
void obstacle_clearances(const Obstacle& o, const Matrix3X& points, double* out, double* lam = nullptr,
                         Matrix3X* direction = nullptr);
double obstacle_clearance(const Obstacle& o, const Matrix3X& points, double* scratch);

// --- constraint kinds (ergsim/erg/constraints/), the Python classes' attributes -----------------

struct TorqueLimit {  // TorqueConstraint, eq. (34)
  Vec tau_max;        // Nm
};
struct JointRange {  // JointPositionConstraint, eqs. (16), (35)
  Vec q_min, q_max;  // rad
  double delta, zeta;
};
struct JointSpeed {  // JointVelocityConstraint, eq. (36)
  Vec dq_max;        // rad/s
};
struct EESpeed {                     // EEVelocityConstraint, eq. (37)
  double linear_max, angular_max;    // m/s, rad/s
};
struct TerminalEnergy {  // TerminalEnergyConstraint, eq. (41)
  double e_term;         // J
};
struct TerminalClearance {      // TerminalClearanceConstraint: Gamma(q_v) - V
  std::vector<int> obstacles;   // indices into the kernel's obstacles
  std::vector<Vec> bounds;      // b per clearance entry of each, m / sqrt(J)
};
struct TerminalJointRange {  // TerminalJointRangeConstraint: Gamma_q(q_v) - V
  Vec q_min, q_max;          // rad (K_P is the kernel's)
};
struct TerminalSpeed {               // TerminalSpeedConstraint: the linearised tail's speed bounds
  Vec dq_max;                        // rad/s
  double linear_max, angular_max;    // m/s, rad/s
};
struct TerminalTorque {  // TerminalTorqueConstraint: the linearised tail's torque bounds
  Vec tau_max;           // Nm
};
struct ObstacleTerm {  // an obstacle kind's constraint, eqs. (38)-(40)
  int obstacle;        // index into the kernel's obstacles
};
using ConstraintParameters = std::variant<TorqueLimit, JointRange, JointSpeed, EESpeed, TerminalEnergy,
                                          TerminalClearance, TerminalJointRange, TerminalSpeed, TerminalTorque,
                                          ObstacleTerm>;

struct Constraint {
  std::string name;
  double kappa;
  bool dsm;
  ConstraintParameters parameters;
};

// The governor's parameters (Governor.__init__ and its Predictors), bound by name.
struct KernelParameters {
  std::string urdf;                       // the model's URDF text (RobotModel.description.urdf)
  Vec3 ee_offset = Vec3::Zero();          // end-effector point in the frame of joint n, m
  int ee_frame = 0;                       // the end-effector frame's id
  Matrix extra_offsets = Matrix(0, 3);    // the body's extra points in the frame of joint n (e x 3), m
  Vec kp, kd;                             // PD gains, Nm/rad and Nm s/rad
  double eta = 0.05;                      // rad, eq. (14)
  double period = 0.01;                   // s, the ERG's update period
  double prediction_dt = 0.002;           // s
  int prediction_steps = 100;
  double safeguard_dt = 0.001;            // s
  int safeguard_steps = 200;
  bool safeguarded = true;
  int max_halvings = 10;
  // Run the safeguard's acceptance rollout of q_r on a second thread, concurrently with the main
  // prediction, when rho_rep = 0 (then the full step's candidate is q_r whatever Delta is); its
  // result is used only for a candidate bitwise equal to q_r, so the tick is the sequential one.
  bool speculative_safeguard = true;
};

// One configuration q (ergsim.robot.model.Configuration): points always, the rest on demand.
struct Configuration {
  Vec q;
  Matrix3X points;
  std::vector<Matrix3X> jacobians;  // per body point, 3 x n
  Vec gravity;
  bool have_jacobians = false, have_gravity = false;
};

struct DsmResult {
  double delta = 0.0;
  bool valid = false;
  bool stopped = false;  // the rollout stopped early: a margin was already <= 0
};

struct Trajectory {
  Matrix q, dq, tau;  // (N+1) x n, (N+1) x n, N x n
  Matrix points;      // (N+1) x (3 P)
  Matrix ee_twist;    // (N+1) x 6
  double terminal_energy = 0.0;
  bool valid = false;
};

struct TickTimes {
  double nf = 0, prediction = 0, margins = 0, dsm = 0, safeguard = 0, total = 0;  // ms
};

// The closed loop linearised about q_v (ergsim.erg.constraints.terminal_limits.LinearisedTail),
// in matrices of at most 2 x MAX_TAIL_JOINTS states: the modes of A, their LU factorisation and
// the speed and torque outputs of each mode, cached for the last q_v.
constexpr int MAX_TAIL_JOINTS = 7;
constexpr int MAX_TAIL_STATES = 2 * MAX_TAIL_JOINTS;
using TailMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, MAX_TAIL_STATES, MAX_TAIL_STATES>;
using TailComplexMatrix =
    Eigen::Matrix<std::complex<double>, Eigen::Dynamic, Eigen::Dynamic, 0, MAX_TAIL_STATES, MAX_TAIL_STATES>;
using TailComplexVector = Eigen::Matrix<std::complex<double>, Eigen::Dynamic, 1, 0, MAX_TAIL_STATES, 1>;
constexpr int MAX_TAIL_OUTPUTS = 2 * MAX_TAIL_JOINTS + 2;
using TailOutputs = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, MAX_TAIL_OUTPUTS, MAX_TAIL_STATES>;
using JointMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, MAX_TAIL_JOINTS, MAX_TAIL_JOINTS>;
using JointVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, MAX_TAIL_JOINTS, 1>;

struct TailWorkspace {
  Vec q_v;             // the q_v the modes are for
  bool cached = false;
  bool ok = false;     // the eigen-decomposition succeeded
  JointMatrix mass;
  Eigen::LLT<JointMatrix> mass_llt;
  TailMatrix a;
  Eigen::EigenSolver<TailMatrix> eigen;
  Eigen::PartialPivLU<TailComplexMatrix> modes_lu;
  // (2n + 2) x 2n: |qdot_j|, ||J_v w||, ||J_w w|| of each mode's velocity part, |(C_tau w)_j| of the mode
  TailOutputs outputs;
  JointMatrix gravity_derivative;  // dg/dq at q_v, Nm/rad
  JointVector gravity;             // |g(q_v)|, Nm
  TailComplexVector state, coefficients;
  Eigen::Matrix<double, 6, Eigen::Dynamic> jacobian;
};

// What one rollout (Kernel::dsm) writes: two rollouts on two workspaces can run at once.
struct RolloutWorkspace {
  Data data;                // the rollout's dynamics: g(q_k), aba, the kinetic energy
  Data config_data;         // the terminal sets' kinematics at q_v and the tail's modes
  Configuration terminal;   // q_v's body points (the terminal clearance set)
  Matrix3X points;          // the body points of state k, m
  Vec q, dq, ddq, tau;      // q_k (rad), dq_k (rad/s), ddq_k (rad/s^2), tau_{k+1} (Nm)
  Vec offset;               // q_v - q_N, rad
  Vec running;              // each DSM constraint's least margin so far
  Vec clearances;           // one obstacle's clearances, m
  TailWorkspace tail;
  // tail_bounds holds the bounds of the current horizon's end (tail_bounds_ok whether they are
  // finite); the speed and torque sets share them within one dsm() call.
  Vec tail_bounds;
  bool tail_bounds_current = false, tail_bounds_ok = false;
  // Set by the main thread when a speculative rollout's result will not be used: the rollout
  // stops at its next step (its result is then meaningless and discarded). Null for the main one.
  const std::atomic<bool>* cancel = nullptr;
};

class Kernel {
 public:
  explicit Kernel(const KernelParameters& parameters);
  ~Kernel();
  // The worker thread holds `this`: a kernel is neither copied nor moved.
  Kernel(const Kernel&) = delete;
  Kernel& operator=(const Kernel&) = delete;
  Kernel(Kernel&&) = delete;
  Kernel& operator=(Kernel&&) = delete;

  int nq() const { return n_; }
  int n_points() const { return n_points_; }

  // Building the constraint list (in the governor's order).
  int add_obstacle(const Obstacle& obstacle);
  void add_constraint(const std::string& name, double kappa, bool dsm, const ConstraintParameters& parameters);

  Obstacle& obstacle(int i) { return obstacles_.at(i); }
  const std::vector<Constraint>& constraints() const { return constraints_; }
  std::vector<std::string> dsm_names() const;
  int n_dsm() const { return int(dsm_index_.size()); }

  // The body points at q (3 x P), in the configuration workspace.
  const Matrix3X& body_points(const Vec& q);
  // (rho_att, rho_rep) at q_v towards q_r, eqs. (13)-(15).
  void navigation(const Vec& q_v, const Vec& q_r, Vec& rho_att, Vec& rho_rep);
  // Delta of eq. (43) and the scaled terms for the prediction from (q, dq) with q_v held, at the
  // prediction's step (`safeguard` false) or the safeguard's; `stop_at_zero` lets the rollout stop
  // as soon as a margin is <= 0 (then the terms are partial and Delta is 0).
  DsmResult dsm(const Vec& q, const Vec& dq, const Vec& q_v, bool safeguard, bool stop_at_zero, double* terms,
                Trajectory* trajectory = nullptr);
  // The steady-state margins of the DSM constraints at q_v, in DSM order.
  void steady_state_margins(const Vec& q_v, double* out);
  // The linearised tail's bounds (LinearisedTail.bounds): 2n + 2 entries into `out`, the speeds
  // (n joints, then the end-effector's linear and angular) and the torques; false if the modes
  // could not be computed.
  bool tail_bounds(const Vec& q_v, const Vec& q, const Vec& dq, double* out);
  // One ERG tick (Governor.update): writes the new q_v, the terms, rho_att, rho_rep.
  struct TickResult {
    double delta, fraction;
    int predictions;
    bool valid;
  };
  TickResult tick(const Vec& q, const Vec& dq, const Vec& q_v, const Vec& q_r, Vec& q_v_out, double* terms,
                  Vec& rho_att, Vec& rho_rep, TickTimes& times);

  Trajectory make_trajectory(bool safeguard) const;

  long workspace_allocations() const { return allocations_; }
  // Ticks whose acceptance rollout of q_r came from the second thread; ticks that started one
  // and did not use it (the safeguard tested another candidate first, or none); ticks that
  // needed it before the worker had begun it (the main thread ran it itself).
  long speculative_used() const { return speculative_used_; }
  long speculative_discarded() const { return speculative_discarded_; }
  long speculative_unstarted() const { return speculative_unstarted_; }
  // A 100-step (or `steps`) rollout of bare Pinocchio calls, gravity + aba per step: the floor.
  double bare_rollout(const Vec& q, const Vec& dq, const Vec& q_v, int steps, double dt);

 private:
  // What the margins over the horizon read at one step of the rollout.
  struct StepState {
    int k, steps;
    const Vec& q;
    const Vec& dq;
    const Vec& tau;
    const Matrix3X& points;
    const Vec3& linear;
    const Vec3& angular;
  };
  // What the terminal margins read at the horizon's end.
  struct TerminalState {
    const Vec& q_v;
    const Vec& q;
    const Vec& dq;
    double energy;  // V(q_N, dq_N, q_v), eq. (42), J
  };

  void configure(Configuration& config, const Vec& q, Data& data);
  void configure(Configuration& config, const Vec& q) { configure(config, q, config_data_); }
  void allocate(RolloutWorkspace& workspace);
  DsmResult dsm(RolloutWorkspace& w, const Vec& q, const Vec& dq, const Vec& q_v, bool safeguard, bool stop_at_zero,
                double* terms, Trajectory* trajectory);
  void need_jacobians(Configuration& config);
  void need_gravity(Configuration& config);
  void repulsion(Configuration& config, Vec& total);
  void obstacle_repulsion(const Obstacle& o, Configuration& config, Vec& total);
  void link_repulsion(const Obstacle& o, Configuration& config, const double* lam, const double* amplitude,
                      const Matrix3X& directions, Vec& total);
  void unit_joint_direction(const Matrix3X& jacobian, const Vec3& direction, double eta, Vec& out);
  // A constraint's margin at one step of the horizon; false for the terminal kinds (no margin there).
  bool step_margin(RolloutWorkspace& w, const Constraint& c, const StepState& s, double& margin);
  // A terminal kind's margin at the horizon's end; false for the others.
  bool terminal_margin(RolloutWorkspace& w, const Constraint& c, const TerminalState& s, double& margin);
  // tail_bounds at the horizon's end, computed once per dsm() call; false if not finite.
  bool current_tail_bounds(RolloutWorkspace& w, const TerminalState& s);
  bool tail_bounds(RolloutWorkspace& w, const Vec& q_v, const Vec& q, const Vec& dq, double* out);
  double steady_state_margin(const Constraint& c, Configuration& config);
  double gamma(const TerminalClearance& c, const Matrix3X& points, double* clearances);
  bool tail_modes(RolloutWorkspace& w, const Vec& q_v);
  bool field_points_on(Configuration& config, const Vec& q_r, const Vec& step);
  // T_s Delta rho (Governor._full_step); `lands` says whether the attraction part reaches q_r.
  void full_step(const Vec& q_v, const Vec& q_r, double delta, const Vec& rho_rep, Vec& step, bool& lands);
  // q_v + fraction step, exactly q_r + (T_s Delta) rho_rep when a full step lands on q_r
  // (Governor._candidate).
  void candidate(const Vec& q_v, const Vec& q_r, const Vec& step, double fraction, bool lands, double reach,
                 const Vec& rho_rep, Vec& out);
  double safeguard(const Vec& q, const Vec& dq, const Vec& q_v, const Vec& q_r, const Vec& step, bool lands,
                   double reach, const Vec& rho_rep, int& predictions);
  // The safeguard's acceptance rollout of `candidate_q_` from (q, dq): the speculative one's
  // result if it was for a bitwise equal candidate, else computed here.
  DsmResult acceptance_rollout(const Vec& q, const Vec& dq);
  // The speculative acceptance rollout (the worker thread's): started for q_v = q_r, used at most
  // once, discarded (cancelled, then waited for) otherwise; every tick ends it before it returns,
  // as the obstacles it reads may move between ticks.
  void start_speculation(const Vec& q, const Vec& dq, const Vec& q_r);
  bool take_speculation(DsmResult& result, double* terms);
  void discard_speculation();
  // Waits (the mutex held by `lock`) until the worker's rollout is done: first a short spin that
  // yields the processor (waking a sleeping thread costs tens of microseconds on a virtual
  // machine, a tenth of a rollout), then on the condition variable.
  void wait_for_speculation(std::unique_lock<std::mutex>& lock);
  void speculation_worker();
  void grow(Matrix3X& m, int cols);
  void grow(Vec& v, int size);

  KernelParameters parameters_;
  Model model_;
  Data config_data_;  // the navigation field's and the safeguard's configurations
  int n_, n_points_;
  double dt_[2];
  int steps_[2];
  Body robot_body_;

  std::deque<Obstacle> obstacles_;  // stable references: Python holds them (Kernel.obstacle)
  std::vector<Constraint> constraints_;
  std::vector<int> dsm_index_;

  // workspaces of the main thread
  Configuration config_, candidate_;
  Matrix3X directions_;
  Vec scratch_, scratch_lam_, scratch_amp_, work_n_, work_n2_, step_, candidate_q_, rep_part_;
  Vec field_att_, field_rep_, current_margins_, candidate_margins_, terms_scratch_;
  Eigen::Matrix<double, 6, Eigen::Dynamic> joint_jacobian_;
  Matrix3X interpolated_;
  Eigen::JacobiSVD<Matrix3X> svd_;
  RolloutWorkspace rollout_;  // the main thread's rollouts
  long allocations_ = 0;

  // The speculative acceptance rollout: its workspace, inputs and result, and the worker thread
  // (started in the constructor when the safeguard and the speculation are on, joined in the
  // destructor). `state_` and `stop_` are guarded by `mutex_`; the inputs are written before a
  // request and the result before `done`, both under the mutex.
  enum class SpeculationState { idle, requested, running, done };
  RolloutWorkspace speculative_rollout_;
  Vec speculative_q_, speculative_dq_, speculative_q_v_, speculative_terms_;
  DsmResult speculative_result_;
  bool speculative_failed_ = false;  // the worker's rollout threw: the main thread reruns it
  bool speculation_open_ = false;    // main thread: this tick's speculation is not yet used or discarded
  std::atomic<bool> speculative_cancel_{false};
  std::atomic<bool> speculative_done_{false};  // state_ == done, readable without the mutex
  std::mutex mutex_;
  std::condition_variable wake_, finished_;
  SpeculationState state_ = SpeculationState::idle;
  bool stop_ = false;
  long speculative_used_ = 0, speculative_discarded_ = 0, speculative_unstarted_ = 0;
  // The process the worker thread runs in: a child made by fork() has no such thread (nor may it
  // touch the mutex, which the thread may have held at the fork), so it ticks on one thread, the
  // same results, and never joins it.
  pid_t owner_pid_ = ::getpid();
  bool speculating() const { return worker_.joinable() && ::getpid() == owner_pid_; }
  std::thread worker_;  // last: started once every member it reads is built
};

}  // namespace ergsim
