// pin_casadi_gen.cpp: Pinocchio's algorithms on casadi::SX, written out as CasADi C code.
//
//   pin_casadi_gen MODEL.txt OUTDIR
//
// Used by benchmarks/peers.py (the pip wheel of Pinocchio has no pinocchio.casadi module, so the
// CasADi path is built here from the wheel's C++ headers and the casadi wheel's libcasadi).  MODEL.txt
// is written by peers.py from a symgen robot file: "n gx gy gz", then per joint "prismatic R[9] p[3]
// mass com[3] inertia[6] Rbody[9] pbody[3]" (joint placement in the parent frame; body placement in
// the joint frame, inertia about the COM: xx yy zz xy xz yz), as pin_kernels.cpp builds it.
//
// For each of M (crba, upper triangle mirrored), C (computeCoriolisMatrix), G
// (computeGeneralizedGravity), tau (rnea) and h (nonLinearEffects = C q̇ + G) two functions are
// written: pin_<f> with the model's numbers baked in (as Pinocchio's CasADi path is used), and
// pin_<f>_phi with the standard parameters (10 per body, Inertia::FromDynamicParameters) as a last
// input.  Each as OUTDIR/pin_<f>[_phi].c and, for the operation counts, OUTDIR/pin_<f>[_phi].casadi.
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include <casadi/casadi.hpp>

#include "pinocchio/autodiff/casadi.hpp"
#include "pinocchio/multibody.hpp"
#include "pinocchio/algorithm/crba.hpp"
#include "pinocchio/algorithm/rnea.hpp"

namespace {
using SX = casadi::SX;
using ADModel = pinocchio::ModelTpl<SX>;
using ADData = pinocchio::DataTpl<SX>;
using ADVector = Eigen::Matrix<SX, Eigen::Dynamic, 1>;

pinocchio::SE3 read_placement(std::istream &in) {
  Eigen::Matrix3d R;
  Eigen::Vector3d p;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) in >> R(i, j);
  in >> p[0] >> p[1] >> p[2];
  return pinocchio::SE3(R, p);
}

pinocchio::Model read_model(const char *path) {
  std::ifstream in(path);
  int n;
  Eigen::Vector3d g;
  in >> n >> g[0] >> g[1] >> g[2];
  pinocchio::Model model;
  model.gravity = pinocchio::Motion(g, Eigen::Vector3d::Zero());
  for (int i = 0; i < n; ++i) {
    int prismatic;
    in >> prismatic;
    const pinocchio::SE3 joint = read_placement(in);
    double mass, I[6];
    Eigen::Vector3d com;
    in >> mass >> com[0] >> com[1] >> com[2];
    for (double &v : I) in >> v;
    const pinocchio::SE3 body = read_placement(in);
    const std::string name = "joint" + std::to_string(i + 1);
    const auto id = prismatic ? model.addJoint(i, pinocchio::JointModelPZ(), joint, name)
                              : model.addJoint(i, pinocchio::JointModelRZ(), joint, name);
    Eigen::Matrix3d inertia;
    inertia << I[0], I[3], I[4], I[3], I[1], I[5], I[4], I[5], I[2];
    model.appendBodyToJoint(id, pinocchio::Inertia(mass, com, inertia), body);
  }
  if (!in) {
    std::cerr << path << ": cannot read the model\n";
    std::exit(2);
  }
  return model;
}

ADVector from_sx(const SX &x) {
  ADVector v(x.size1());
  for (casadi_int k = 0; k < x.size1(); ++k) v[k] = x(k);
  return v;
}

template <typename Derived>
SX to_sx(const Eigen::MatrixBase<Derived> &m) {
  SX out = SX::zeros(m.rows(), m.cols());
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) out(i, j) = m(i, j);
  return out;
}

void write(const std::string &dir, const std::string &name, const std::vector<SX> &inputs, const SX &output) {
  casadi::Function f(name, inputs, {output});
  f.generate(name + ".c", casadi::Dict{{"with_header", true}});
  std::rename((name + ".c").c_str(), (dir + "/" + name + ".c").c_str());
  std::rename((name + ".h").c_str(), (dir + "/" + name + ".h").c_str());
  f.save(dir + "/" + name + ".casadi");
}

void write_all(const pinocchio::Model &model, const std::string &dir, bool parameters) {
  ADModel ad = model.cast<SX>();
  const int n = model.nv;
  SX q = SX::sym("q", n), v = SX::sym("qd", n), a = SX::sym("qdd", n), phi = SX::sym("phi", 10 * n);
  if (parameters) {
    for (int i = 1; i <= n; ++i) {
      Eigen::Matrix<SX, 10, 1> pi;
      for (int k = 0; k < 10; ++k) pi[k] = phi(10 * (i - 1) + k);
      ad.inertias[i] = pinocchio::InertiaTpl<SX>::FromDynamicParameters(pi);
    }
  }
  const std::string suffix = parameters ? "_phi" : "";
  auto with_phi = [&](std::vector<SX> inputs) {
    if (parameters) inputs.push_back(phi);
    return inputs;
  };
  const ADVector qa = from_sx(q), va = from_sx(v), aa = from_sx(a);
  {
    ADData data(ad);
    pinocchio::crba(ad, data, qa);
    data.M.triangularView<Eigen::StrictlyLower>() = data.M.transpose().triangularView<Eigen::StrictlyLower>();
    write(dir, "pin_M" + suffix, with_phi({q}), to_sx(data.M));
  }
  {
    ADData data(ad);
    write(dir, "pin_C" + suffix, with_phi({q, v}), to_sx(pinocchio::computeCoriolisMatrix(ad, data, qa, va)));
  }
  {
    ADData data(ad);
    write(dir, "pin_G" + suffix, with_phi({q}), to_sx(pinocchio::computeGeneralizedGravity(ad, data, qa)));
  }
  {
    ADData data(ad);
    write(dir, "pin_tau" + suffix, with_phi({q, v, a}), to_sx(pinocchio::rnea(ad, data, qa, va, aa)));
  }
  {
    ADData data(ad);
    write(dir, "pin_h" + suffix, with_phi({q, v}), to_sx(pinocchio::nonLinearEffects(ad, data, qa, va)));
  }
}
}  // namespace

int main(int argc, char **argv) {
  if (argc != 3) {
    std::cerr << "usage: pin_casadi_gen MODEL.txt OUTDIR\n";
    return 2;
  }
  const pinocchio::Model model = read_model(argv[1]);
  write_all(model, argv[2], false);
  write_all(model, argv[2], true);
  return 0;
}
