# A single-span integral bridge: one 30 m span between two abutments on 6 m columns and 15 m piles.
name: single-span example
material: {E: 35.0e+9, rho: 2400.0}
element_m: 0.5
damping_ratio: 0.02
deck: {EI: 1.032e+11, rho_A: 2.284e+4}
spans_m: [30.0]
supports:
  - name: west
    title: West abutment
    column_height_m: 6.0
    column: {EI: 8.694e+8, rho_A: 4241.0}
    pile: {EI: 2.2266e+9, rho_A: 6785.8, length_m: 15.0}
  - name: east
    title: East abutment
    column_height_m: 6.0
    column: {EI: 1.0626e+9, rho_A: 4241.0}
    pile: {EI: 2.2266e+9, rho_A: 6785.8, length_m: 15.0}
