# three_span.yaml with the sensors `scourwatch design --noise-density 25` proposed
name: three-span example
material:
  E: 35000000000.0
  rho: 2400.0
element_m: 0.5
damping_ratio: 0.02
deck:
  EI: 103200000000.0
  rho_A: 22840.0
spans_m:
- 20.0
- 30.0
- 20.0
soil:
  k_subgrade: 16667000.0
  gamma_eff: 9000.0
  delta_deg: 25.0
  K_lateral_earth: 1.0
  z_mob_m: 0.00254
  shaft_perimeter_m: 18.85
supports:
- name: west
  title: West abutment
  column_height_m: 6.0
  column:
    EI: 869400000.0
    rho_A: 4241.0
  pile:
    EI: 2226600000.0
    rho_A: 6785.8
    length_m: 15.0
  soil:
    k_subgrade: 20000000.0
- name: p1
  title: Pier 1
  column_height_m: 9.0
  column:
    EI: 39806550000.0
    rho_A: 17325.0
  pile:
    EI: 4348800000.0
    rho_A: 8482.3
    length_m: 15.0
  soil:
    layers:
    - to_m: 4.0
      k_subgrade: 8000000.0
    - to_m: 15.0
      k_subgrade: 16667000.0
- name: p2
  title: Pier 2
  column_height_m: 9.0
  column:
    EI: 39806550000.0
    rho_A: 17325.0
  pile:
    EI: 4348800000.0
    rho_A: 8482.3
    length_m: 15.0
- name: east
  title: East abutment
  column_height_m: 6.0
  column:
    EI: 1062600000.0
    rho_A: 4241.0
  pile:
    EI: 2226600000.0
    rho_A: 6785.8
    length_m: 15.0
sensors:
- name: S1
  support: west
  height_m: 0.5
- name: S2
  support: p1
  height_m: 0.0
- name: S3
  support: p2
  height_m: 0.0
- name: S4
  support: east
  height_m: 0.0
- name: S5
  support: p1
  height_m: 9.0
