# A three-span integral bridge (an example): 20 + 30 + 20 m, abutments on 6 m columns,
# piers 9 m tall standing in the river, softer layered sand at pier 1, stiffer sand at the west
# abutment's bank. Sections as the paper's abutments and pier.
name: three-span example
material: {E: 35.0e+9, rho: 2400.0}
element_m: 0.5
damping_ratio: 0.02
deck: {EI: 1.032e+11, rho_A: 2.284e+4}
spans_m: [20.0, 30.0, 20.0]
soil:
  k_subgrade: 16667.0e+3
  gamma_eff: 9.0e+3
  delta_deg: 25.0
  K_lateral_earth: 1.0
  z_mob_m: 0.00254
  shaft_perimeter_m: 18.85
supports:
  - name: west
    title: West abutment
    column_height_m: 6.0
    column: {EI: 8.694e+8, rho_A: 4241.0}
    pile: {EI: 2.2266e+9, rho_A: 6785.8, length_m: 15.0}
    soil: {k_subgrade: 20000.0e+3}
  - name: p1
    title: Pier 1
    column_height_m: 9.0
    column: {EI: 3.980655e+10, rho_A: 17325.0}
    pile: {EI: 4.3488e+9, rho_A: 8482.3, length_m: 15.0}
    soil:
      layers:
        - {to_m: 4.0, k_subgrade: 8000.0e+3}
        - {to_m: 15.0, k_subgrade: 16667.0e+3}
  - name: p2
    title: Pier 2
    column_height_m: 9.0
    column: {EI: 3.980655e+10, rho_A: 17325.0}
    pile: {EI: 4.3488e+9, rho_A: 8482.3, length_m: 15.0}
  - name: east
    title: East abutment
    column_height_m: 6.0
    column: {EI: 1.0626e+9, rho_A: 4241.0}
    pile: {EI: 2.2266e+9, rho_A: 6785.8, length_m: 15.0}
