// The URDF plants' RK4 step, and the matrix work of the 3-D control law 2, in C++ on
// Pinocchio's own model (issues 15 and 16, speed): the same stages, in the same order, as
// the Python steps in models/urdf.py and models/mta6.py, with no Python between the four
// `aba` calls; the law's task terms and null-space damping as UrdfModel.task_terms_inverse
// and control/apm_se3._null_damping_inv compute them.
//
// Built by `space-docking native build` (space_docking/models/native.py) against the
// Pinocchio that Python imports; the Python steps stay as the reference and the fallback.
// Each function takes the pinocchio.Model and pinocchio.Data objects the Python model holds
// (boost.python hands over the C++ objects themselves) and numpy vectors (eigenpy).
//
// Floating point: the vector sums are written in the Python steps' order, and the build
// passes -ffp-contract=off, so `rk4_vector` and `rk4_payload` give the Python steps' numbers
// bit for bit; `rk4_free_flyer` sums the two RK4 combinations term by term where Python uses
// one matrix product (BLAS), so the two agree to round-off (tested in test_native.py).
#include <cmath>

#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>

#include <boost/python.hpp>
#include <eigenpy/eigenpy.hpp>

namespace bp = boost::python;
using Model = pinocchio::Model;
using Data = pinocchio::Data;
using VecX = Eigen::VectorXd;
using CRef = Eigen::Ref<const VecX>;
using MatX = Eigen::MatrixXd;

namespace {

// Through Eigen::Ref and plain vectors, so the calls land on the explicit instantiations
// in libpinocchio_default (a few seconds' build instead of minutes).
VecX aba(const Model &m, Data &d, const VecX &q, const VecX &v, const VecX &tau) {
  return pinocchio::aba(m, d, CRef(q), CRef(v), CRef(tau));
}

VecX integrate(const Model &m, const VecX &q, const VecX &dv) {
  VecX out(m.nq);
  pinocchio::integrate(m, q, dv, out);
  return out;
}

void check(const Model &m, const VecX &q, const VecX &v, const VecX &tau) {
  if (q.size() != m.nq || v.size() != m.nv || tau.size() != m.nv) {
    PyErr_SetString(PyExc_ValueError, "native step: q, v and tau must have nq, nv and nv values");
    bp::throw_error_already_set();
  }
}

// R vec (sign 1) or R^T vec (sign -1) for the unit quaternion (x, y, z, w) at q[3..6]:
// vec + 2 w (r x vec) + 2 r x (r x vec), as urdf._rotate writes it.
void rotate(const VecX &q, const double *vec, double sign, double *out) {
  const double x = sign * q[3], y = sign * q[4], z = sign * q[5], w = q[6];
  const double vx = vec[0], vy = vec[1], vz = vec[2];
  const double tx = 2.0 * (y * vz - z * vy), ty = 2.0 * (z * vx - x * vz),
               tz = 2.0 * (x * vy - y * vx);
  out[0] = vx + w * tx + y * tz - z * ty;
  out[1] = vy + w * ty + z * tx - x * tz;
  out[2] = vz + w * tz + x * ty - y * tx;
}

// The classical step of urdf.UrdfModel._rk4_vector / mta6.Mta6Model.rk4_step, with
// `before(stage time)` called where the Python step writes the payload body.
template <typename Before>
bp::tuple rk4_classical(const Model &m, Data &d, const VecX &q, const VecX &v, const VecX &tau,
                        double t, double h, Before before) {
  const double hh = 0.5 * h;
  before(t);
  const VecX a1 = aba(m, d, q, v, tau);
  const VecX q2 = q + hh * v, v2 = v + hh * a1;
  before(t + hh);
  const VecX a2 = aba(m, d, q2, v2, tau);
  const VecX q3 = q + hh * v2, v3 = v + hh * a2;
  const VecX a3 = aba(m, d, q3, v3, tau);
  const VecX q4 = q + h * v3, v4 = v + h * a3;
  before(t + h);
  const VecX a4 = aba(m, d, q4, v4, tau);
  const double h6 = h / 6.0;
  const VecX qn = q + h6 * (v + 2.0 * v2 + 2.0 * v3 + v4);
  const VecX vn = v + h6 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
  return bp::make_tuple(qn, vn);
}

bp::tuple rk4_vector(const Model &m, Data &d, const VecX &q, const VecX &v, const VecX &tau,
                     double h) {
  check(m, q, v, tau);
  return rk4_classical(m, d, q, v, tau, 0.0, h, [](double) {});
}

// urdf.UrdfModel.rk4_step for a free flyer, on the mixed model (translation in world axes,
// then a spherical joint): u = (R v_lin, w, joints); the configuration moves by
// h u + h^2/6 (a1 + a2 + a3), the velocity is u + h/6 (a1 + 2 a2 + 2 a3 + a4); the base's
// linear velocity is turned back to the base frame with the new attitude.
bp::tuple rk4_free_flyer(const Model &mm, Data &dm, const VecX &q, const VecX &v,
                         const VecX &tau, double h) {
  check(mm, q, v, tau);
  if (mm.nq < 7 || mm.nv < 6) {
    PyErr_SetString(PyExc_ValueError, "native step: a free flyer has nq >= 7 and nv >= 6");
    bp::throw_error_already_set();
  }
  const double hh = 0.5 * h;
  VecX u = v;
  rotate(q, v.data(), 1.0, u.data());
  const VecX a1 = aba(mm, dm, q, u, tau);
  const VecX u2 = u + hh * a1;
  const VecX a2 = aba(mm, dm, integrate(mm, q, VecX(hh * u)), u2, tau);
  const VecX u3 = u + hh * a2;
  const VecX a3 = aba(mm, dm, integrate(mm, q, VecX(hh * u2)), u3, tau);
  const VecX u4 = u + h * a3;
  const VecX a4 = aba(mm, dm, integrate(mm, q, VecX(h * u3)), u4, tau);
  const double c = h * h / 6.0, h6 = h / 6.0, h3 = h / 3.0;
  const VecX dq = h * u + c * a1 + c * a2 + c * a3;
  VecX vn = u + h6 * a1 + h3 * a2 + h3 * a3 + h6 * a4;
  const VecX qn = integrate(mm, q, dq);
  const double lin[3] = {vn[0], vn[1], vn[2]};
  rotate(qn, lin, -1.0, vn.data());
  return bp::make_tuple(qn, vn);
}

// mta6.Mta6Model.rk4_step with a time-varying payload: the carrying body (joint `joint`)
// written at each stage time as mta6.Mta6Model._body_at builds it, from the body's own
// dynamic parameters `pi0` (10), the payload law `law` (mass, its amplitude, centre
// distance, amplitude, inertia, amplitude, offset angle, amplitude, angular frequency,
// phase) and the geometry `geo` (the centre's origin, the tip's y and z axes: 9 values).
// The model is left holding the body at t + h (the Python model is told).
bp::tuple rk4_payload(Model &m, Data &d, const VecX &q, const VecX &v, const VecX &tau,
                      double t, double h, int joint, const VecX &pi0, const VecX &law,
                      const VecX &geo) {
  check(m, q, v, tau);
  if (joint < 1 || joint >= static_cast<int>(m.njoints) || pi0.size() != 10 ||
      law.size() != 10 || geo.size() != 9) {
    PyErr_SetString(PyExc_ValueError,
                    "native step: payload joint index, pi0 (10), law (10), geo (9) expected");
    bp::throw_error_already_set();
  }
  auto body = [&](double ts) {
    const double sn = std::sin(law[8] * ts + law[9]);
    const double me = law[0] + law[1] * sn, lce = law[2] + law[3] * sn,
                 ie = law[4] + law[5] * sn, de = law[6] + law[7] * sn;
    const double cd = lce * std::cos(de), sd = lce * std::sin(de);
    const double cx = geo[0] + (cd * geo[3] + sd * geo[6]),
                 cy = geo[1] + (cd * geo[4] + sd * geo[7]),
                 cz = geo[2] + (cd * geo[5] + sd * geo[8]);
    const double mx = me * cx, my = me * cy, mz = me * cz;
    Eigen::Matrix<double, 10, 1> pi;
    pi << pi0[0] + me, pi0[1] + mx, pi0[2] + my, pi0[3] + mz,
        pi0[4] + ie + (my * cy + mz * cz), pi0[5] - mx * cy,
        pi0[6] + ie + (mx * cx + mz * cz), pi0[7] - mx * cz, pi0[8] - my * cz,
        pi0[9] + ie + (mx * cx + my * cy);
    m.inertias[static_cast<std::size_t>(joint)] = pinocchio::Inertia::FromDynamicParameters(pi);
  };
  return rk4_classical(m, d, q, v, tau, t, h, body);
}

// UrdfModel.task_terms_inverse and the law's errors in one call: the hand's position error
// p_d - p (3), attitude error log3(R_d R^T) (3), the GJM J* (6 x n), X = J* M*^-1 (6 x n)
// and the task twist J* qd (6); None when the joint block of M^-1 is not positive definite
// (the Python model then takes its Schur form).
// `Minv`: pin.computeMinverse(model, data, q) from Python (its q form has no explicit
// instantiation to link to; building it here would cost minutes), either half filled.
bp::object task_errors_inverse(const Model &m, Data &d, const MatX &Minv, const VecX &q,
                               const VecX &qd, int frame, int nb, const VecX &p_d,
                               const MatX &R_d) {
  const Eigen::Index n = m.nv - nb;
  if (q.size() != m.nq || qd.size() != n || p_d.size() != 3 || R_d.rows() != 3 ||
      R_d.cols() != 3 || Minv.rows() != m.nv || Minv.cols() != m.nv || frame < 0 ||
      frame >= static_cast<int>(m.nframes)) {
    PyErr_SetString(PyExc_ValueError, "native task terms: M^-1 (nv x nv), q (nq), qd (n), "
                                      "p_d (3), R_d (3 x 3), a frame index");
    bp::throw_error_already_set();
  }
  MatX Mi = Minv;
  Mi.triangularView<Eigen::StrictlyLower>() = Minv.transpose();  // the upper half's
  pinocchio::computeJointJacobians(m, d, CRef(q));
  const pinocchio::SE3 &oMf = pinocchio::updateFramePlacement(m, d, frame);
  Data::Matrix6x J = Data::Matrix6x::Zero(6, m.nv);
  pinocchio::getFrameJacobian(m, d, frame, pinocchio::LOCAL_WORLD_ALIGNED, J);
  const MatX Xt = J * Mi.rightCols(n);
  MatX Js;
  if (nb == 0) {
    Js = J;
  } else {
    Eigen::LLT<MatX> llt(Mi.bottomRightCorner(n, n));
    if (llt.info() != Eigen::Success) return bp::object();
    Js = llt.solve(Xt.transpose()).transpose();
  }
  const VecX ep = p_d - oMf.translation();
  const Eigen::Matrix3d Rerr = R_d * oMf.rotation().transpose();
  const VecX eth = pinocchio::log3(Rerr);
  const VecX twist = Js * qd;
  return bp::make_tuple(ep, eth, Js, Xt, twist);
}

// control/apm_se3._null_damping_inv's Cholesky form: -N^T Kn N qd + J^T f, with
// G = X J^T and P^T = G^-1 X; None when G is not positive definite or its determinant is
// below rcond^2 (trace G)^6 (the Python law then takes the SVD form).
bp::object null_space_effort(const MatX &J, const MatX &Xt, const VecX &qd, const VecX &twist,
                             const VecX &kn, const VecX &f, double rcond) {
  const Eigen::Index n = J.cols();
  if (J.rows() != 6 || Xt.rows() != 6 || Xt.cols() != n || qd.size() != n ||
      twist.size() != 6 || kn.size() != n || f.size() != 6) {
    PyErr_SetString(PyExc_ValueError, "native null-space effort: J, X (6 x n), qd, kn (n), "
                                      "twist, f (6)");
    bp::throw_error_already_set();
  }
  const MatX G = Xt * J.transpose();
  Eigen::LLT<MatX> llt(G);
  if (llt.info() != Eigen::Success) return bp::object();
  const VecX diag = llt.matrixL().toDenseMatrix().diagonal();
  double det = 1.0;
  for (Eigen::Index i = 0; i < diag.size(); ++i) det *= diag[i];
  det *= det;
  if (!(det > rcond * rcond * std::pow(G.trace(), static_cast<double>(G.rows()))))
    return bp::object();
  const MatX Pt = llt.solve(Xt);                                 // G^-1 X (6 x n)
  const VecX z = kn.cwiseProduct(qd - Pt.transpose() * twist);   // Kn N qd
  const VecX tau = J.transpose() * (Pt * z + f) - z;
  return bp::object(tau);
}

}  // namespace

BOOST_PYTHON_MODULE(_native) {
  bp::import("pinocchio");  // its converters: Model, Data, numpy <-> Eigen
  bp::def("rk4_vector", &rk4_vector,
          "rk4_vector(model, data, q, v, tau, h) -> (q, v): the classical RK4 step");
  bp::def("rk4_free_flyer", &rk4_free_flyer,
          "rk4_free_flyer(mixed_model, mixed_data, q, v, tau, h) -> (q, v)");
  bp::def("rk4_payload", &rk4_payload,
          "rk4_payload(model, data, q, v, tau, t, h, joint, pi0, law, geo) -> (q, v)");
  bp::def("task_errors_inverse", &task_errors_inverse,
          "task_errors_inverse(model, data, Minv, q, qd, frame, nb, p_d, R_d) -> "
          "(e_p, e_theta, J*, J* M*^-1, J* qd) or None");
  bp::def("null_space_effort", &null_space_effort,
          "null_space_effort(J*, X, qd, twist, kn, f, rcond) -> tau or None");
}
