# Hembrug 100 CNC cross-slide, the thesis baseline (Table 2.3): z and x both 32 mm screws
# with a 6 mm lead, 500 Hz position clock / 8 kHz speed clock, no DSC.
#
# Printed in the thesis: masses (Table 2.3), screw lengths (§2.1.3), effective lengths
# (Table 2.3), the 1.6e8 N/m chain and 1.5e4 N s/m damping. Confidential there and
# chosen here so the chain and inertias reproduce Table 2.3: bearing and nut stiffness
# (catalogue-like 1e9 and 5e8 N/m), side plates (the remainder of 1/1.6e8), rotor inertia
# (m1 = 1200 / 1500 kg less screw and coupling inertia).
name: hembrug100
description: Hembrug 100 CNC baseline (thesis Table 2.3)
axes:
  z:
    screw: {diameter: 32 mm, lead: 6 mm, length: 0.72 m, effective_length: 0.5 m, supports: fixed-supported}
    stiffness:
      side_plate: 3.45e9 N/m
      bearings: 1.0e9 N/m
      nut: {stiffness: 5.0e8 N/m, reference_diameter: 32 mm}
      damping_per_nut_stiffness: 3.0e-5 s      # c = 1.5e4 N s/m at the 32 mm nut
    masses: {nut: 1 kg, slide: 349 kg}          # m2 = 350 kg
    motor: {rotor_inertia: 6.86e-4 kg*m^2, coupling_inertia: 1.0e-4 kg*m^2, torque_constant: 1.5 N*m/A}
    drive: {position_clock: 500 Hz, speed_clock: 8 kHz, dsc: false}
    controller: auto
  x:
    screw: {diameter: 32 mm, lead: 6 mm, length: 0.64 m, effective_length: 0.3 m, supports: fixed-supported}
    stiffness:
      side_plate: 6.79e8 N/m
      bearings: 1.0e9 N/m
      nut: {stiffness: 5.0e8 N/m, reference_diameter: 32 mm}
      damping_per_nut_stiffness: 3.0e-5 s
    masses: {nut: 1 kg, slide: 119 kg}          # m2 = 120 kg
    motor: {rotor_inertia: 4.77e-4 kg*m^2, coupling_inertia: 1.0e-4 kg*m^2, torque_constant: 1.5 N*m/A}
    drive: {position_clock: 500 Hz, speed_clock: 8 kHz, dsc: false}
    controller: auto
