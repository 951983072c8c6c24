# The paper's bridge (Hasan et al.): two 25 m spans on three integral supports, each on
# a 15 m pile line in medium dense sand; Table 1's sections (LHS abutment −10 % EI, RHS +10 %).
# `scourwatch modes --bridge bridges/paper.yaml` gives Table 4, as `scourwatch modes` does.
name: the paper's two-span bridge
material: {E: 35.0e+9, rho: 2400.0}
element_m: 0.5
damping_ratio: 0.02
deck: {EI: 1.032e+11, rho_A: 2.284e+4}
spans_m: [25.0, 25.0]
soil:
  k_subgrade: 16667.0e+3
  gamma_eff: 9.0e+3
  delta_deg: 25.0
  K_lateral_earth: 1.0
  z_mob_m: 0.00254
  shaft_perimeter_m: 18.84955592153876   # 6π: the pile group's combined perimeter
supports:
  - name: lhs
    title: LHS abutment
    column_height_m: 6.0
    column: {EI: 8.694e+8, rho_A: 4241.0}
    pile: {EI: 2.2266e+9, rho_A: 6785.8, length_m: 15.0}
  - name: pier
    title: pier
    column_height_m: 6.0
    column: {EI: 3.980655e+10, rho_A: 17325.0}
    pile: {EI: 4.3488e+9, rho_A: 8482.3, length_m: 15.0}
  - name: rhs
    title: RHS abutment
    column_height_m: 6.0
    column: {EI: 1.0626e+9, rho_A: 4241.0}
    pile: {EI: 2.2266e+9, rho_A: 6785.8, length_m: 15.0}
sensors:                     # the paper's: the anti-nodes of M4 (S1), M1 (S2), M5 (S3) and M6 (S4)
  - {name: S1, support: lhs, height_m: 0.5}
  - {name: S2, support: pier, height_m: 6.0}
  - {name: S3, support: rhs, height_m: 0.5}
  - {name: S4, support: pier, height_m: 0.0}
