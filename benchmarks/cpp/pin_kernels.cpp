// pin_kernels.cpp: header-only Pinocchio behind the C interface of pin_kernels.h.
//
// Compiled once per flag set by benchmarks/pinocchio_compare.py and cached under
// benchmarks/build/.  PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION is left undefined, so every
// algorithm is instantiated here with the flags of the benchmark and no Pinocchio library
// is linked; no parser is included.
#include <cmath>

#include <Eigen/Core>
#include <Eigen/LU>

#include "pinocchio/multibody.hpp"
#include "pinocchio/algorithm/crba.hpp"
#include "pinocchio/algorithm/rnea.hpp"
#include "pinocchio/algorithm/regressor.hpp"

#include "pin_kernels.h"

namespace {
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using ConstVec = Eigen::Map<const Eigen::VectorXd>;

pinocchio::SE3 placement(const double R[9], const double p[3]) {
  Eigen::Matrix3d rot;
  rot << R[0], R[1], R[2], R[3], R[4], R[5], R[6], R[7], R[8];
  return pinocchio::SE3(rot, Eigen::Vector3d(p[0], p[1], p[2]));
}

bool all_finite(const double *x, int len) {
  for (int i = 0; i < len; ++i) {
    if (!std::isfinite(x[i])) {
      return false;
    }
  }
  return true;
}
}  // namespace

struct pk_robot {
  pinocchio::Model model;
  pinocchio::Data *data = nullptr;
  int n = 0;
  Eigen::VectorXd viscous, alpha, Kr, xbar, e, v, w, qr_d, qr_dd, r, tau, grad, phi_next;
  RowMatrix J, Jdot;
  Eigen::PartialPivLU<Eigen::MatrixXd> lu;
  double dt = 1e-3, pivot_tolerance = 1e-10;
};

extern "C" {

pk_robot *pk_create(const double gravity[3]) {
  pk_robot *pk = new pk_robot;
  pk->model.gravity = pinocchio::Motion(Eigen::Vector3d(gravity[0], gravity[1], gravity[2]), Eigen::Vector3d::Zero());
  return pk;
}

int pk_add_joint(pk_robot *pk, int parent, int prismatic, const double R[9], const double p[3]) {
  const std::string name = "joint" + std::to_string(pk->model.njoints);
  if (prismatic) {
    return static_cast<int>(pk->model.addJoint(parent, pinocchio::JointModelPZ(), placement(R, p), name));
  }
  return static_cast<int>(pk->model.addJoint(parent, pinocchio::JointModelRZ(), placement(R, p), name));
}

void pk_append_body(pk_robot *pk, int joint, double mass, const double com[3], const double inertia[6],
                    const double R[9], const double p[3]) {
  Eigen::Matrix3d I;
  I << inertia[0], inertia[3], inertia[4], inertia[3], inertia[1], inertia[5], inertia[4], inertia[5], inertia[2];
  pk->model.appendBodyToJoint(joint, pinocchio::Inertia(mass, Eigen::Vector3d(com[0], com[1], com[2]), I),
                              placement(R, p));
}

void pk_finalize(pk_robot *pk, const double viscous[]) {
  const int n = pk->model.nv;
  pk->n = n;
  pk->data = new pinocchio::Data(pk->model);
  pk->viscous = ConstVec(viscous, n);
  pk->alpha = Eigen::VectorXd::Ones(n);
  pk->Kr = Eigen::VectorXd::Ones(n);
  for (Eigen::VectorXd *x : {&pk->xbar, &pk->e, &pk->v, &pk->w, &pk->qr_d, &pk->qr_dd, &pk->r, &pk->tau}) {
    x->setZero(n);
  }
  pk->grad.setZero(10 * n);
  pk->phi_next.setZero(10 * n);
  pk->J.setZero(n, n);
  pk->Jdot.setZero(n, n);
  pk->lu = Eigen::PartialPivLU<Eigen::MatrixXd>(n);
}

int pk_nv(const pk_robot *pk) { return pk->n; }

void pk_destroy(pk_robot *pk) {
  delete pk->data;
  delete pk;
}

void pk_set_gains(pk_robot *pk, const double alpha[], const double Kr[], double dt, double pivot_tolerance) {
  pk->alpha = ConstVec(alpha, pk->n);
  pk->Kr = ConstVec(Kr, pk->n);
  pk->dt = dt;
  pk->pivot_tolerance = pivot_tolerance;
}

void pk_standard_parameters(const pk_robot *pk, double phi_std[]) {
  for (int i = 1; i < pk->model.njoints; ++i) {
    Eigen::Map<Eigen::Matrix<double, 10, 1>>(phi_std + 10 * (i - 1)) = pk->model.inertias[i].toDynamicParameters();
  }
}

double pk_crba(pk_robot *pk, const double *q) {
  const Eigen::MatrixXd &M = pinocchio::crba(pk->model, *pk->data, ConstVec(q, pk->n));
  return M(0, pk->n - 1);
}

double pk_coriolis(pk_robot *pk, const double *q, const double *qd) {
  const Eigen::MatrixXd &C =
    pinocchio::computeCoriolisMatrix(pk->model, *pk->data, ConstVec(q, pk->n), ConstVec(qd, pk->n));
  return C(pk->n - 1, 0);
}

double pk_gravity(pk_robot *pk, const double *q) {
  return pinocchio::computeGeneralizedGravity(pk->model, *pk->data, ConstVec(q, pk->n))(pk->n - 1);
}

double pk_rnea(pk_robot *pk, const double *q, const double *qd, const double *qdd) {
  const int n = pk->n;
  const ConstVec v(qd, n);
  Eigen::VectorXd &tau = pk->data->tau;
  pinocchio::rnea(pk->model, *pk->data, ConstVec(q, n), v, ConstVec(qdd, n));
  tau.array() += pk->viscous.array() * v.array();  // Pinocchio's rnea has no viscous friction
  return tau(n - 1);
}

double pk_nle(pk_robot *pk, const double *q, const double *qd) {
  const int n = pk->n;
  const ConstVec v(qd, n);
  Eigen::VectorXd &h = pk->data->nle;
  pinocchio::nonLinearEffects(pk->model, *pk->data, ConstVec(q, n), v);
  h.array() += pk->viscous.array() * v.array();  // as pk_rnea: Pinocchio has no viscous friction
  return h(n - 1);
}

double pk_regressor(pk_robot *pk, const double *q, const double *qd, const double *qdd) {
  const int n = pk->n;
  const Eigen::MatrixXd &Y =
    pinocchio::computeJointTorqueRegressor(pk->model, *pk->data, ConstVec(q, n), ConstVec(qd, n), ConstVec(qdd, n));
  return Y(0, 10 * n - 1);
}

int pk_step(pk_robot *pk, pk_kinematics_fn kinematics, double *phi_std, const double *q, const double *qd,
            const double *xbar_d, const double *xbar_d_dot, const double *xbar_d_ddot, double *tau_out) {
  const int n = pk->n;
  pinocchio::Data &data = *pk->data;
  for (int i = 0; i < n; ++i) {
    tau_out[i] = 0.0;
  }
  if (!(all_finite(q, n) && all_finite(qd, n) && all_finite(xbar_d, n) && all_finite(xbar_d_dot, n) &&
        all_finite(xbar_d_ddot, n) && all_finite(phi_std, 10 * n))) {
    return 2;
  }
  const ConstVec qv(q, n), qdv(qd, n), xd(xbar_d, n), xd_dot(xbar_d_dot, n), xd_ddot(xbar_d_ddot, n);
  kinematics(q, qd, pk->xbar.data(), pk->J.data(), pk->Jdot.data());  // the generated x̄, J̄, J̄̇
  pk->lu.compute(pk->J);
  const double scale = pk->J.cwiseAbs().maxCoeff();
  if (!std::isfinite(scale) || pk->lu.matrixLU().diagonal().cwiseAbs().minCoeff() < pk->pivot_tolerance * scale) {
    const Eigen::VectorXd &g = pinocchio::computeGeneralizedGravity(pk->model, data, qv);
    Eigen::Map<Eigen::VectorXd>(tau_out, n) = g - pk->Kr.cwiseProduct(qdv);
    return 1;
  }
  pk->e = xd - pk->xbar;                                         // Eq. (14)
  pk->v = xd_dot + pk->alpha.cwiseProduct(pk->e);
  pk->qr_d = pk->lu.solve(pk->v);                                // Eq. (16)
  pk->w = xd_ddot;
  pk->w.noalias() -= pk->Jdot * pk->qr_d;
  pk->v = xd_dot;
  pk->v.noalias() -= pk->J * qdv;                                // ė
  pk->w += pk->alpha.cwiseProduct(pk->v);
  pk->qr_dd = pk->lu.solve(pk->w);
  pk->r = pk->qr_d - qdv;
  pinocchio::crba(pk->model, data, qv);
  pinocchio::computeCoriolisMatrix(pk->model, data, qv, qdv);
  pinocchio::computeGeneralizedGravity(pk->model, data, qv);
  Eigen::VectorXd &tau = pk->tau;                                // Eq. (20): M q̈_r + C q̇_r + G + F q̇ + K_r r + J̄ᵀe
  tau = data.g + pk->viscous.cwiseProduct(qdv) + pk->Kr.cwiseProduct(pk->r);
  tau.noalias() += data.M.selfadjointView<Eigen::Upper>() * pk->qr_dd;
  tau.noalias() += data.C * pk->qr_d;
  tau.noalias() += pk->J.transpose() * pk->e;
  // Eq. (21) stand-in: Pinocchio's regressor at (q, q̇, q̈_r) in place of Ȳ
  const Eigen::MatrixXd &Y = pinocchio::computeJointTorqueRegressor(pk->model, data, qv, qdv, pk->qr_dd);
  pk->grad.noalias() = Y.transpose() * pk->r;
  pk->phi_next = Eigen::Map<const Eigen::VectorXd>(phi_std, 10 * n) + pk->dt * pk->grad;
  if (!(all_finite(tau.data(), n) && all_finite(pk->phi_next.data(), 10 * n))) {
    return 3;
  }
  Eigen::Map<Eigen::VectorXd>(tau_out, n) = tau;
  Eigen::Map<Eigen::VectorXd>(phi_std, 10 * n) = pk->phi_next;
  return 0;
}

void pk_get_M(const pk_robot *pk, double *M) {
  Eigen::Map<RowMatrix>(M, pk->n, pk->n) = pk->data->M.selfadjointView<Eigen::Upper>();
}

void pk_get_C(const pk_robot *pk, double *C) { Eigen::Map<RowMatrix>(C, pk->n, pk->n) = pk->data->C; }

void pk_get_g(const pk_robot *pk, double *g) { Eigen::Map<Eigen::VectorXd>(g, pk->n) = pk->data->g; }

void pk_get_tau(const pk_robot *pk, double *tau) { Eigen::Map<Eigen::VectorXd>(tau, pk->n) = pk->data->tau; }

void pk_get_nle(const pk_robot *pk, double *h) { Eigen::Map<Eigen::VectorXd>(h, pk->n) = pk->data->nle; }

void pk_get_regressor(const pk_robot *pk, double *Y) {
  Eigen::Map<RowMatrix>(Y, pk->n, 10 * pk->n) = pk->data->jointTorqueRegressor;
}

}  // extern "C"
