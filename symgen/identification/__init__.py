"""Identification: from a rig's logs to φ̂(0), parameter bounds and a physically valid robot file.

The stage after simulation (it reuses the simulation's cache of generated code to evaluate the
regressor Y through the generated C).  One module per step, data flowing one way:

| module | step |
| --- | --- |
| `model.py` | the prior with friction on every joint, the base map φ_b = P φ_std, Y through the C |
| `excitation.py` | `symgen excite`: the finite Fourier series optimised for cond(W) within the limits |
| `log.py` | a rig's CSV log read and checked (one line naming the file and the column) |
| `filtering.py` | zero-phase low-pass and differentiation: q̇, q̈ from quantised encoders |
| `estimation.py` | OLS and WLS on the base parameters, σ and relative σ, the identifiability test |
| `physical.py` | the LMI estimate (Wensing et al. 2017): pseudo-inertias ⪰ 0, friction and armature ≥ 0 |
| `robot_file.py` | the identified robot file: links, friction, `controller.phi0` and `parameter_bounds` |
| `report.py` | residuals, validation and plots of measured against predicted torque |
| `run.py` | `symgen identify`'s steps in order |

May import: the modules of its own package.
"""
