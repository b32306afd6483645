// ergsim._native: the compiled ERG kernel's Python binding (nanobind). ergsim/erg/native.py builds
// a Kernel from a Python Governor and is the only user; the free geometry functions are bound for
// the parity tests and the recorder's clearances; PackedBlock packs the log's queued joint states
// (ergsim/log/writer.py), ErgStateEncoder and ClearanceEncoder its ERG-rate messages.
#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/variant.h>
#include <nanobind/stl/vector.h>

#include <cstring>
#include <limits>

#include "kernel.hpp"
#include "log_messages.hpp"
#include "packed_block.hpp"

namespace nb = nanobind;
using namespace nb::literals;
using namespace ergsim;

namespace {

using Array = nb::ndarray<double, nb::numpy, nb::c_contig, nb::device::cpu>;
using OutVector = nb::ndarray<double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
// A joint vector as the log's PackedBlock takes it: float64, 1-D, any stride, never converted.
using LoggedVector = nb::ndarray<const double, nb::ndim<1>, nb::device::cpu>;

VectorView view_of(const LoggedVector& v) { return VectorView{v.data(), v.stride(0), v.shape(0)}; }

// A value of a logged map: None (not computed: left out) or a float (TypeError for anything
// else: the caller's checked path converts or names it).
bool value_of(nb::handle value, double& out) {
  if (value.is_none()) return false;
  if (!nb::try_cast<double>(value, out)) throw nb::type_error("a value that is not a float");
  return true;
}

// The index among `keys` of a dict's key (ValueError for a name not among them or not a string).
std::size_t key_index(const MapKeys& keys, nb::handle key) {
  if (!PyUnicode_Check(key.ptr())) throw std::invalid_argument("a name that is not a string");
  Py_ssize_t size = 0;
  const char* text = PyUnicode_AsUTF8AndSize(key.ptr(), &size);
  if (text == nullptr) throw nb::python_error();
  const std::size_t i = keys.find(text, std::size_t(size));
  if (i == keys.size()) throw std::invalid_argument("a name not declared");
  return i;
}

void fill(const MapKeys& keys, NamedValues& values, const nb::dict& items) {
  values.clear();
  for (auto [key, value] : items) {
    const std::size_t i = key_index(keys, key);
    if (value_of(value, values.values[i])) values.present[i] = 1;
  }
}

double optional_of(nb::handle value) {
  double out = std::numeric_limits<double>::quiet_NaN();
  value_of(value, out);
  return out;
}

template <std::size_t N>
bool push_vectors(PackedBlock& block, double t, const LoggedVector* const (&vectors)[N]) {
  const double* data[N];
  std::int64_t strides[N];
  std::size_t lengths[N];
  for (std::size_t j = 0; j < N; ++j) {
    data[j] = vectors[j]->data();
    strides[j] = vectors[j]->stride(0);
    lengths[j] = vectors[j]->shape(0);
  }
  return block.push(t, data, strides, lengths, N);
}

Body make_body(const std::vector<int>& starts, const std::vector<int>& ends, const Vec& radii, const Vec& point_radii) {
  if (starts.size() != ends.size() || radii.size() != Eigen::Index(starts.size()))
    throw std::invalid_argument("body: starts, ends and radii must have one entry per segment");
  return Body{starts, ends, radii, point_radii};
}

template <typename T>
T& geometry_of(Obstacle& o, const char* kind) {
  T* geometry = std::get_if<T>(&o.geometry);
  if (geometry == nullptr) throw std::invalid_argument(std::string("this obstacle is not a ") + kind);
  return *geometry;
}

Matrix3X points_from(const Eigen::Ref<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>& points) {
  return points.transpose();
}

nb::ndarray<nb::numpy, double> to_numpy(const Matrix& m, std::vector<size_t> shape) {
  // A row-major copy of `m` with the given shape.
  auto* data = new double[m.size()];
  Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(data, m.rows(), m.cols()) = m;
  nb::capsule owner(data, [](void* p) noexcept { delete[] static_cast<double*>(p); });
  return nb::ndarray<nb::numpy, double>(data, shape.size(), shape.data(), owner);
}

}  // namespace

NB_MODULE(_native, m) {
  m.doc() = "ergsim's compiled ERG kernel (C++, Pinocchio): the method of ergsim.erg, parity-tested against it";

  // The obstacle geometries (ergsim/obstacles/), by their Python attribute names.
  nb::class_<Wall>(m, "Wall")
      .def(nb::init<Vec3, double>(), "normal"_a, "offset"_a)
      .def_rw("normal", &Wall::normal)
      .def_rw("offset", &Wall::offset);
  nb::class_<Sphere>(m, "Sphere")
      .def(nb::init<Vec3, double>(), "center"_a, "radius"_a)
      .def_rw("center", &Sphere::center)
      .def_rw("radius", &Sphere::radius);
  nb::class_<Cylinder>(m, "Cylinder")
      .def(nb::init<Vec3, Vec3, double>(), "start"_a, "end"_a, "radius"_a)
      .def_rw("start", &Cylinder::start)
      .def_rw("end", &Cylinder::end)
      .def_rw("radius", &Cylinder::radius);
  nb::class_<Box>(m, "Box")
      .def(nb::init<Vec3, Mat3, Vec3>(), "center"_a, "rotation"_a, "half"_a)
      .def_rw("center", &Box::center)
      .def_rw("rotation", &Box::rotation)
      .def_rw("half", &Box::half);

  nb::class_<Obstacle>(m, "Obstacle")
      .def(
          "__init__",
          [](Obstacle* self, const Geometry& geometry, double kappa, double delta, double zeta, double eta,
             const std::vector<int>& starts, const std::vector<int>& ends, const Vec& radii, const Vec& point_radii) {
            new (self) Obstacle{kappa, delta, zeta, eta, make_body(starts, ends, radii, point_radii), geometry};
          },
          "geometry"_a, "kappa"_a, "delta"_a, "zeta"_a, "eta"_a, "starts"_a, "ends"_a, "radii"_a, "point_radii"_a)
      // Moving an obstacle (people's parts, every tick): its kind's geometry in place.
      .def("set_wall",
           [](Obstacle& o, const Vec3& normal, double offset) {
             Wall& w = geometry_of<Wall>(o, "wall");
             w.normal = normal;
             w.offset = offset;
           })
      .def("set_sphere",
           [](Obstacle& o, const Vec3& center, double radius) {
             Sphere& s = geometry_of<Sphere>(o, "sphere");
             s.center = center;
             s.radius = radius;
           })
      .def("set_cylinder",
           [](Obstacle& o, const Vec3& start, const Vec3& end, double radius) {
             Cylinder& c = geometry_of<Cylinder>(o, "cylinder");
             c.start = start;
             c.end = end;
             c.radius = radius;
           })
      .def("set_box",
           [](Obstacle& o, const Vec3& center, const Mat3& rotation, const Vec3& half) {
             Box& b = geometry_of<Box>(o, "box");
             b.center = center;
             b.rotation = rotation;
             b.half = half;
           })
      .def("entries", &Obstacle::entries)
      .def(
          "clearances",
          [](const Obstacle& o, const Eigen::Ref<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>& points) {
            const Matrix3X p = points_from(points);
            if (p.cols() != o.body.point_radii.size()) throw std::invalid_argument("points: one row per body point");
            Vec out(o.entries());
            ergsim::obstacle_clearances(o, p, out.data());
            return out;
          },
          "points"_a);

  // Many obstacles' least clearances in one call (the recorder's true clearances, every tick).
  m.def(
      "least_clearances",
      [](const std::vector<const Obstacle*>& obstacles,
         const Eigen::Ref<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>& points, OutVector out) {
        const Matrix3X p = points_from(points);
        if (out.shape(0) != obstacles.size()) throw std::invalid_argument("out: one entry per obstacle");
        double scratch[64];
        for (std::size_t i = 0; i < obstacles.size(); ++i) {
          if (obstacles[i]->entries() > 64) throw std::invalid_argument("too many body entries");
          if (p.cols() != obstacles[i]->body.point_radii.size())
            throw std::invalid_argument("points: one row per body point");
          out.data()[i] = ergsim::obstacle_clearance(*obstacles[i], p, scratch);
        }
      },
      "obstacles"_a, "points"_a, "out"_a);

  m.def(
      "point_segment",
      [](const Vec3& start, const Vec3& end, const Vec3& point) {
        Vec3 closest;
        const double lam = ergsim::point_segment(start, end, point, closest);
        return std::make_tuple(lam, closest);
      },
      "start"_a, "end"_a, "point"_a);
  m.def(
      "segment_segment",
      [](const Vec3& p_start, const Vec3& p_end, const Vec3& t_start, const Vec3& t_end) {
        double lam, mu;
        Vec3 on_p, on_t;
        ergsim::segment_segment(p_start, p_end, t_start, t_end, lam, mu, on_p, on_t);
        return std::make_tuple(lam, mu, on_p, on_t);
      },
      "p_start"_a, "p_end"_a, "t_start"_a, "t_end"_a);
  m.def(
      "segment_box",
      [](const Vec3& start, const Vec3& end, const Vec3& center, const ergsim::Mat3& rotation, const Vec3& half) {
        double lam;
        Vec3 surface, direction;
        const double distance = ergsim::segment_box(start, end, center, rotation, half, lam, &surface, &direction);
        return std::make_tuple(lam, distance, surface, direction);
      },
      "start"_a, "end"_a, "center"_a, "rotation"_a, "half"_a);

  // The constraint kinds (ergsim/erg/constraints/), by their Python attribute names.
  nb::class_<TorqueLimit>(m, "TorqueLimit").def(nb::init<Vec>(), "tau_max"_a).def_rw("tau_max", &TorqueLimit::tau_max);
  nb::class_<JointRange>(m, "JointRange")
      .def(nb::init<Vec, Vec, double, double>(), "q_min"_a, "q_max"_a, "delta"_a, "zeta"_a)
      .def_rw("q_min", &JointRange::q_min)
      .def_rw("q_max", &JointRange::q_max)
      .def_rw("delta", &JointRange::delta)
      .def_rw("zeta", &JointRange::zeta);
  nb::class_<JointSpeed>(m, "JointSpeed").def(nb::init<Vec>(), "dq_max"_a).def_rw("dq_max", &JointSpeed::dq_max);
  nb::class_<EESpeed>(m, "EESpeed")
      .def(nb::init<double, double>(), "linear_max"_a, "angular_max"_a)
      .def_rw("linear_max", &EESpeed::linear_max)
      .def_rw("angular_max", &EESpeed::angular_max);
  nb::class_<TerminalEnergy>(m, "TerminalEnergy")
      .def(nb::init<double>(), "e_term"_a)
      .def_rw("e_term", &TerminalEnergy::e_term);
  nb::class_<TerminalClearance>(m, "TerminalClearance")
      .def(nb::init<std::vector<int>, std::vector<Vec>>(), "obstacles"_a, "bounds"_a)
      .def_rw("obstacles", &TerminalClearance::obstacles)
      .def_rw("bounds", &TerminalClearance::bounds);
  nb::class_<TerminalJointRange>(m, "TerminalJointRange")
      .def(nb::init<Vec, Vec>(), "q_min"_a, "q_max"_a)
      .def_rw("q_min", &TerminalJointRange::q_min)
      .def_rw("q_max", &TerminalJointRange::q_max);
  nb::class_<TerminalSpeed>(m, "TerminalSpeed")
      .def(nb::init<Vec, double, double>(), "dq_max"_a, "linear_max"_a, "angular_max"_a)
      .def_rw("dq_max", &TerminalSpeed::dq_max)
      .def_rw("linear_max", &TerminalSpeed::linear_max)
      .def_rw("angular_max", &TerminalSpeed::angular_max);
  nb::class_<TerminalTorque>(m, "TerminalTorque")
      .def(nb::init<Vec>(), "tau_max"_a)
      .def_rw("tau_max", &TerminalTorque::tau_max);
  nb::class_<ObstacleTerm>(m, "ObstacleTerm").def(nb::init<int>(), "obstacle"_a).def_rw("obstacle", &ObstacleTerm::obstacle);

  // The governor's parameters, set by name (NativeGovernor).
  nb::class_<KernelParameters>(m, "KernelParameters")
      .def(nb::init<>())
      .def_rw("urdf", &KernelParameters::urdf)
      .def_rw("ee_offset", &KernelParameters::ee_offset)
      .def_rw("ee_frame", &KernelParameters::ee_frame)
      .def_rw("extra_offsets", &KernelParameters::extra_offsets)
      .def_rw("kp", &KernelParameters::kp)
      .def_rw("kd", &KernelParameters::kd)
      .def_rw("eta", &KernelParameters::eta)
      .def_rw("period", &KernelParameters::period)
      .def_rw("prediction_dt", &KernelParameters::prediction_dt)
      .def_rw("prediction_steps", &KernelParameters::prediction_steps)
      .def_rw("safeguard_dt", &KernelParameters::safeguard_dt)
      .def_rw("safeguard_steps", &KernelParameters::safeguard_steps)
      .def_rw("safeguarded", &KernelParameters::safeguarded)
      .def_rw("max_halvings", &KernelParameters::max_halvings)
      .def_rw("speculative_safeguard", &KernelParameters::speculative_safeguard);

  // The log's queued joint states (ergsim.log.messages.PackedBlock is the Python reference).
  nb::class_<PackedBlock>(m, "PackedBlock")
      .def(
          "__init__",
          [](PackedBlock* self, const nb::bytes& message, std::size_t time_offset,
             const std::vector<std::size_t>& vector_offsets, std::size_t joints, std::size_t capacity, double max_time) {
            new (self) PackedBlock(std::string(message.c_str(), message.size()), time_offset, vector_offsets, joints,
                                   capacity, max_time);
          },
          "message"_a, "time_offset"_a, "vector_offsets"_a, "joints"_a, "capacity"_a, "max_time"_a)
      .def_prop_ro("size", &PackedBlock::size)
      .def_prop_ro("capacity", &PackedBlock::capacity)
      .def_prop_ro("joints", &PackedBlock::joints)
      .def_prop_ro("vectors", &PackedBlock::vectors)
      .def_prop_ro("count", &PackedBlock::count)
      .def_prop_ro("earliest", &PackedBlock::earliest)
      .def(
          "push",
          [](PackedBlock& b, double t, const LoggedVector& q, const LoggedVector& dq, const LoggedVector& tau_cmd,
             const LoggedVector& tau_applied) { return push_vectors(b, t, {&q, &dq, &tau_cmd, &tau_applied}); },
          "t"_a, "q"_a.noconvert(), "dq"_a.noconvert(), "tau_cmd"_a.noconvert(), "tau_applied"_a.noconvert())
      .def(
          "push_measured",
          [](PackedBlock& b, double t, const LoggedVector& q, const LoggedVector& dq, const LoggedVector& tau_cmd,
             const LoggedVector& tau_applied, const LoggedVector& q_measured, const LoggedVector& dq_measured) {
            return push_vectors(b, t, {&q, &dq, &tau_cmd, &tau_applied, &q_measured, &dq_measured});
          },
          "t"_a, "q"_a.noconvert(), "dq"_a.noconvert(), "tau_cmd"_a.noconvert(), "tau_applied"_a.noconvert(),
          "q_measured"_a.noconvert(), "dq_measured"_a.noconvert())
      .def("take", [](PackedBlock& b) {
        // The queued messages as (bytes, log time ns), in order; the block emptied.
        std::vector<std::tuple<nb::bytes, std::uint64_t>> out;
        out.reserve(b.count());
        for (std::size_t k = 0; k < b.count(); ++k)
          out.emplace_back(nb::bytes(reinterpret_cast<const char*>(b.message(k)), b.size()), b.log_time(k));
        b.clear();
        return out;
      });

  // The log's ERG-rate messages (protobuf's deterministic serialisation is the reference).
  nb::class_<ErgStateEncoder>(m, "ErgStateEncoder")
      .def(nb::init<std::vector<std::string>, std::vector<std::string>>(), "term_names"_a, "part_names"_a)
      .def(
          "encode",
          [](ErgStateEncoder& e, double t, const LoggedVector& q_r, const LoggedVector& q_v, nb::handle delta,
             const nb::dict& delta_terms, const LoggedVector& rho_att, const LoggedVector& rho_rep,
             const nb::dict& compute_ms, nb::handle step_fraction, std::int64_t predictions) {
            fill(e.terms(), e.term_values(), delta_terms);
            fill(e.parts(), e.part_values(), compute_ms);
            if (predictions < 0 || predictions > std::int64_t(std::numeric_limits<std::uint32_t>::max()))
              throw std::invalid_argument("ErgState: predictions outside uint32");
            const std::string& out = e.encode(t, view_of(q_r), view_of(q_v), optional_of(delta), view_of(rho_att),
                                              view_of(rho_rep), optional_of(step_fraction),
                                              std::uint32_t(predictions));
            return nb::bytes(out.data(), out.size());
          },
          "t"_a, "q_r"_a.noconvert(), "q_v"_a.noconvert(), "delta"_a.none(), "delta_terms"_a, "rho_att"_a.noconvert(),
          "rho_rep"_a.noconvert(), "compute_ms"_a, "step_fraction"_a.none(), "predictions"_a);

  nb::class_<ClearanceEncoder>(m, "ClearanceEncoder")
      .def(nb::init<std::vector<std::string>, const std::vector<std::string>&, std::vector<std::string>>(),
           "obstacle_names"_a, "perceived_names"_a, "limit_names"_a)
      .def(
          "encode",
          [](ClearanceEncoder& e, double t, const nb::dict& obstacles, const nb::dict& limits) {
            static const char* const fields[ClearanceEncoder::kEntryFields] = {"clearance", "mesh_clearance",
                                                                               "perceived_clearance", "delta"};
            e.clear();
            for (auto [name, values] : obstacles) {
              const std::size_t i = key_index(e.obstacles(), name);
              if (!PyDict_Check(values.ptr())) throw nb::type_error("an obstacle's values that are not a dict");
              e.seen()[i] = 1;
              for (auto [key, value] : nb::borrow<nb::dict>(values)) {
                if (!PyUnicode_Check(key.ptr())) throw std::invalid_argument("a key that is not a string");
                const char* text = PyUnicode_AsUTF8(key.ptr());
                if (text == nullptr) throw nb::python_error();
                std::size_t f = 0;
                while (f < ClearanceEncoder::kEntryFields && std::strcmp(text, fields[f]) != 0) ++f;
                if (f == ClearanceEncoder::kEntryFields) throw std::invalid_argument("an unknown clearance key");
                if (f == 2 && !e.perceived(i)) throw std::invalid_argument("perceived_clearance of an obstacle not perceived");
                const std::size_t k = i * ClearanceEncoder::kEntryFields + f;
                if (value_of(value, e.entries().values[k])) e.entries().present[k] = 1;
              }
            }
            fill(e.limits(), e.limit_values(), limits);
            const std::string& out = e.encode(t);
            return nb::bytes(out.data(), out.size());
          },
          "t"_a, "obstacles"_a, "limits"_a);

  nb::class_<Kernel>(m, "Kernel")
      .def(nb::init<const KernelParameters&>(), "parameters"_a)
      .def_prop_ro("nq", &Kernel::nq)
      .def_prop_ro("n_points", &Kernel::n_points)
      .def("add_obstacle", &Kernel::add_obstacle, "obstacle"_a)
      .def("obstacle", [](Kernel& k, int i) -> Obstacle& { return k.obstacle(i); }, nb::rv_policy::reference_internal)
      .def("add_constraint", &Kernel::add_constraint, "name"_a, "kappa"_a, "dsm"_a, "parameters"_a)
      .def("dsm_names", &Kernel::dsm_names)
      .def_prop_ro("workspace_allocations", &Kernel::workspace_allocations)
      .def_prop_ro("speculative_used", &Kernel::speculative_used)
      .def_prop_ro("speculative_discarded", &Kernel::speculative_discarded)
      .def_prop_ro("speculative_unstarted", &Kernel::speculative_unstarted)
      .def("body_points",
           [](Kernel& k, const Vec& q) {
             const Matrix3X& p = k.body_points(q);
             return Matrix(p.transpose());
           })
      .def("navigation",
           [](Kernel& k, const Vec& q_v, const Vec& q_r) {
             Vec att(k.nq()), rep(k.nq());
             k.navigation(q_v, q_r, att, rep);
             return std::make_tuple(att, rep);
           })
      .def("steady_state_margins",
           [](Kernel& k, const Vec& q_v) {
             Vec out(k.n_dsm());
             k.steady_state_margins(q_v, out.data());
             return out;
           })
      .def("tail_bounds",
           [](Kernel& k, const Vec& q_v, const Vec& q, const Vec& dq) {
             Vec out(2 * k.nq() + 2);
             if (!k.tail_bounds(q_v, q, dq, out.data())) out.setConstant(std::numeric_limits<double>::infinity());
             return out;
           })
      .def(
          "dsm",
          [](Kernel& k, const Vec& q, const Vec& dq, const Matrix& candidates, bool safeguard, bool stop_at_zero) {
            // Delta (K,), the terms (K, m), valid (K,) and stopped (K,) for K candidate q_v (rows).
            const Eigen::Index count = candidates.rows();
            Vec deltas(count);
            Matrix terms(count, k.n_dsm());
            Eigen::Matrix<bool, Eigen::Dynamic, 1> valid(count), stopped(count);
            Vec row_terms(k.n_dsm());
            {
              nb::gil_scoped_release release;
              for (Eigen::Index c = 0; c < count; ++c) {
                const Vec q_v = candidates.row(c).transpose();
                const auto r = k.dsm(q, dq, q_v, safeguard, stop_at_zero, row_terms.data());
                deltas[c] = r.delta;
                terms.row(c) = row_terms.transpose();
                valid[c] = r.valid;
                stopped[c] = r.stopped;
              }
            }
            return std::make_tuple(deltas, terms, valid, stopped);
          },
          "q"_a, "dq"_a, "candidates"_a, "safeguard"_a = false, "stop_at_zero"_a = false)
      .def(
          "predict",
          [](Kernel& k, const Vec& q, const Vec& dq, const Vec& q_v, bool safeguard) {
            // The trajectory (only when asked): q, dq, tau, points (N+1, P, 3), ee_twist, V, valid, terms.
            ergsim::Trajectory t = k.make_trajectory(safeguard);
            Vec terms(k.n_dsm());
            const auto r = k.dsm(q, dq, q_v, safeguard, false, terms.data(), &t);
            const size_t steps = size_t(t.tau.rows());
            nb::dict out;
            out["q"] = t.q;
            out["dq"] = t.dq;
            out["tau"] = t.tau;
            out["points"] = to_numpy(t.points, {steps + 1, size_t(k.n_points()), 3});
            out["ee_twist"] = t.ee_twist;
            out["terminal_energy"] = t.terminal_energy;
            out["valid"] = r.valid;
            out["delta"] = r.delta;
            out["terms"] = terms;
            return out;
          },
          "q"_a, "dq"_a, "q_v"_a, "safeguard"_a = false)
      .def(
          "tick",
          [](Kernel& k, const Vec& q, const Vec& dq, const Vec& q_v, const Vec& q_r, OutVector q_v_out,
             OutVector terms, OutVector rho_att, OutVector rho_rep, OutVector times) {
            // One ERG tick with the GIL released; results into the caller's arrays (no Python objects
            // but the returned tuple): (Delta, step fraction, predictions, valid).
            const size_t n = size_t(k.nq());
            if (q_v_out.shape(0) != n || rho_att.shape(0) != n || rho_rep.shape(0) != n ||
                terms.shape(0) != size_t(k.n_dsm()) || times.shape(0) != 6)
              throw std::invalid_argument("tick: output arrays of the wrong size");
            Kernel::TickResult r;
            {
              nb::gil_scoped_release release;
              Eigen::Map<Vec> out_q_v(q_v_out.data(), n), att(rho_att.data(), n), rep(rho_rep.data(), n);
              thread_local Vec q_v_new, att_buf, rep_buf;
              q_v_new.resize(n);
              att_buf.resize(n);
              rep_buf.resize(n);
              ergsim::TickTimes t;
              r = k.tick(q, dq, q_v, q_r, q_v_new, terms.data(), att_buf, rep_buf, t);
              out_q_v = q_v_new;
              att = att_buf;
              rep = rep_buf;
              double* tm = times.data();
              tm[0] = t.nf;
              tm[1] = t.prediction;
              tm[2] = t.margins;
              tm[3] = t.dsm;
              tm[4] = t.safeguard;
              tm[5] = t.total;
            }
            return std::make_tuple(r.delta, r.fraction, r.predictions, r.valid);
          },
          "q"_a, "dq"_a, "q_v"_a, "q_r"_a, "q_v_out"_a, "terms"_a, "rho_att"_a, "rho_rep"_a, "times"_a)
      .def(
          "bare_rollout_ms",
          [](Kernel& k, const Vec& q, const Vec& dq, const Vec& q_v, int steps, double dt) {
            nb::gil_scoped_release release;
            return k.bare_rollout(q, dq, q_v, steps, dt);
          },
          "q"_a, "dq"_a, "q_v"_a, "steps"_a = 100, "dt"_a = 0.002);
}
