# Hembrug 100 CNC cross-slide, the thesis baseline (Table 2.3): z and x both 32 mm screws
# with a 6 mm lead, 500 Hz position clock / 8 kHz speed clock, no DSC.
#
# Printed in the thesis: masses (Table 2.3), screw lengths (§2.1.3), effective lengths
# (Table 2.3), the 1.6e8 N/m chain and 1.5e4 N s/m damping. Confidential there and
# chosen here so the chain and inertias reproduce Table 2.3: bearing and nut stiffness
# (catalogue-like 2e9 and 5e8 N/m), side plates (the remainder of 1/1.6e8), rotor inertia
# (m1 = 1500 / 1200 kg less screw and coupling inertia).
#
# The screw's EA/L uses the thread root diameter d1 (issue 13), here derived: ball
# Dw = min(0.62 lead, 0.2 d0) = 3.72 mm (a catalogue 32-6 has 3.969 mm balls), d1 = d0 -
# 0.8 Dw = 29.02 mm. With d1 the z screw alone (EA/L 2.78e8) leaves 1/1.6e8 - 1/2.78e8 -
# 1/5e8 = 6.5e-10 m/N for bearings and side plate, less than the 1e9 N/m bearings that
# were chosen before d1; the bearings are therefore 2e9 N/m (a preloaded angular-contact
# set for a 32 mm screw) and the side plates the remainder: z 6.61e9, x 6.29e8 N/m.
#
# Catalogue data, chosen (not from the thesis) for a 32 mm / 6 mm precision double nut
# and a servo motor of the rotor inertias above: dynamic load rating Ca 22 kN, preload
# 1.5 kN (7 % Ca), internal ball return (DN limit 140 000 mm rpm); motor rated (stall)
# torque 8 / 6 N m, peak 24 / 18 N m (3 x), 6000 rpm. The duty cycle is a generic turning
# cycle (rapid 10 m/min, roughing 2000 N at 0.5 m/min, finishing 500 N at 0.2 m/min),
# hydrostatic guideways (no Coulomb friction).
name: hembrug100
description: Hembrug 100 CNC baseline (thesis Table 2.3)
axes:
  z:
    screw: {diameter: 32 mm, lead: 6 mm, length: 0.72 m, effective_length: 0.5 m, supports: fixed-supported}
    stiffness:
      side_plate: 6.61e9 N/m
      bearings: 2.0e9 N/m
      nut: {stiffness: 5.0e8 N/m, reference_diameter: 32 mm}
      damping_per_nut_stiffness: 3.0e-5 s      # c = 1.5e4 N s/m at the 32 mm nut
    masses: {nut: 1 kg, slide: 349 kg}          # m2 = 350 kg
    motor:
      {rotor_inertia: 6.86e-4 kg*m^2, coupling_inertia: 1.0e-4 kg*m^2, torque_constant: 1.5 N*m/A,
       rated_torque: 8 N*m, peak_torque: 24 N*m, max_speed: 6000 rpm}
    nut: {dynamic_load_rating: 22 kN, preload: 1.5 kN, type: internal_return}
    duty:
      steps:
        - {name: rapid, force: 0 N, speed: 10 m/min, fraction: 0.1}
        - {name: roughing, force: 2000 N, speed: 0.5 m/min, fraction: 0.4}
        - {name: finishing, force: 500 N, speed: 0.2 m/min, fraction: 0.5}
      load_factor: 1.2                           # fw: smooth running (THK 1.0-1.2)
    drive: {position_clock: 500 Hz, speed_clock: 8 kHz, dsc: false}
    controller: auto
  x:
    screw: {diameter: 32 mm, lead: 6 mm, length: 0.64 m, effective_length: 0.3 m, supports: fixed-supported}
    stiffness:
      side_plate: 6.29e8 N/m
      bearings: 2.0e9 N/m
      nut: {stiffness: 5.0e8 N/m, reference_diameter: 32 mm}
      damping_per_nut_stiffness: 3.0e-5 s
    masses: {nut: 1 kg, slide: 119 kg}          # m2 = 120 kg
    motor:
      {rotor_inertia: 4.77e-4 kg*m^2, coupling_inertia: 1.0e-4 kg*m^2, torque_constant: 1.5 N*m/A,
       rated_torque: 6 N*m, peak_torque: 18 N*m, max_speed: 6000 rpm}
    nut: {dynamic_load_rating: 22 kN, preload: 1.5 kN, type: internal_return}
    duty:
      steps:
        - {name: rapid, force: 0 N, speed: 10 m/min, fraction: 0.1}
        - {name: roughing, force: 2000 N, speed: 0.5 m/min, fraction: 0.4}
        - {name: finishing, force: 500 N, speed: 0.2 m/min, fraction: 0.5}
      load_factor: 1.2
    drive: {position_clock: 500 Hz, speed_clock: 8 kHz, dsc: false}
    controller: auto
