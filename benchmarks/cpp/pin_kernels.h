/*
 * pin_kernels.h: a C interface to header-only Pinocchio for benchmarks/pinocchio_compare.py.
 *
 * pin_kernels.cpp is compiled once per flag set (it is the slow part of the build) and knows
 * nothing about any particular arm: the per-arm driver builds the model through
 * pk_add_joint / pk_append_body with numbers written by the Python script.
 * Inputs are read in place (Eigen::Map), outputs stay in pinocchio::Data; every kernel returns
 * one entry of its result so that the caller can feed a sink.
 */
#ifndef PIN_KERNELS_H
#define PIN_KERNELS_H

#ifdef __cplusplus
extern "C" {
#endif

typedef struct pk_robot pk_robot;

/* x̄, J̄ (row-major), J̄̇ (row-major) from q, q̇: the generated <name>_kinematics */
typedef void (*pk_kinematics_fn)(const double *q, const double *qd, double *xbar, double *Jbar, double *Jbar_dot);

pk_robot *pk_create(const double gravity[3]);
/* R row-major 3x3, p translation; returns the new joint's index */
int pk_add_joint(pk_robot *pk, int parent, int prismatic, const double R[9], const double p[3]);
/* inertia about the COM: xx, yy, zz, xy, xz, yz */
void pk_append_body(pk_robot *pk, int joint, double mass, const double com[3], const double inertia[6],
                    const double R[9], const double p[3]);
/* after the last body: viscous friction diagonal (n values), then Data is created */
void pk_finalize(pk_robot *pk, const double viscous[]);
int pk_nv(const pk_robot *pk);
void pk_destroy(pk_robot *pk);

/* controller gains of the Pinocchio-assembled step (same values as <name>_init) */
void pk_set_gains(pk_robot *pk, const double alpha[], const double Kr[], double dt, double pivot_tolerance);
/* standard parameters of the model (10 per body, Pinocchio's order) into phi_std[10 n] */
void pk_standard_parameters(const pk_robot *pk, double phi_std[]);

double pk_crba(pk_robot *pk, const double *q);
double pk_coriolis(pk_robot *pk, const double *q, const double *qd);
double pk_gravity(pk_robot *pk, const double *q);
double pk_rnea(pk_robot *pk, const double *q, const double *qd, const double *qdd); /* + F_d q̇ */
double pk_nle(pk_robot *pk, const double *q, const double *qd); /* nonLinearEffects + F_d q̇ */
double pk_regressor(pk_robot *pk, const double *q, const double *qd, const double *qdd);
/* one controller period assembled from Pinocchio calls; phi_std[10 n] is updated (Eq. 21 stand-in) */
int pk_step(pk_robot *pk, pk_kinematics_fn kinematics, double *phi_std, const double *q, const double *qd,
            const double *xbar_d, const double *xbar_d_dot, const double *xbar_d_ddot, double *tau);

/* results of the last call, for the correctness check (row-major; crba: upper triangle mirrored) */
void pk_get_M(const pk_robot *pk, double *M);
void pk_get_C(const pk_robot *pk, double *C);
void pk_get_g(const pk_robot *pk, double *g);
void pk_get_tau(const pk_robot *pk, double *tau);
void pk_get_nle(const pk_robot *pk, double *h);
void pk_get_regressor(const pk_robot *pk, double *Y);

#ifdef __cplusplus
}
#endif

#endif /* PIN_KERNELS_H */
