"""Stage 3, the dynamics: M, Vm, G, friction and the regressors, in four formulations with one role each.

| module          | formulation                                        | role                                          |
|-----------------|----------------------------------------------------|-----------------------------------------------|
| `lagrange`      | symbolic Lagrangian: M from the kinetic energy,    | the *definition* of the model (Eq. 1,         |
|                 | Vm from Christoffel symbols, G = ∂U/∂q, friction   | Property 2); `symgen.derive`, exact proofs    |
| `model`         | `lagrange` assembled into a `Model` with x̄, J̄, J̄̇   | the user API (`derive`, `Model.sympy`)        |
| `energy`        | the same Lagrangian as numbers, from compiled      | the in-product *oracle*: what `generate`      |
|                 | link Jacobians (scales to n = 20)                  | verifies the printed code against             |
| `rnea`          | symbolic recursive Newton–Euler: Y_std, Ȳ_std      | what the C *prints* for G, τ, h, Y, Ȳ, and    |
|                 | (Eq. 19), G, τ with φ folded into the wrenches     | the input of the base-parameter search        |
| `crba`          | symbolic composite-rigid-body algorithm; Vm from   | what the C *prints* for M (~4x fewer          |
|                 | the composite inertias, their rates and momenta    | operations than one RNEA pass per column), Vm |
| `printed_model` | which of the above computes each printed quantity, | the kernels' content (`codegen.collect`)      |
|                 | plus the per-joint terms (FV, FC, IA) added once   |                                               |

The independent oracle of the tests is Pinocchio (tests/oracles.py), not any of these.

Inside the package the flow is lagrange → energy, rnea, crba → model, printed_model.

May import: description, kinematics, numeric, symbolic (each module lists its own).
"""
