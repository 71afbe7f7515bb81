# Screw diameter and lead study (thesis ch. 4 and its "future work": go through the
# design cycle automatically). z and x diameters 16-50 mm, one lead for both axes
# (ch. 4 assumption 7: equal lead and shared kxp), both clock pairs, DSC off/on.
# 6 x 6 x 7 x 2 x 2 = 1008 cases, every one auto-tuned.
kind: study
name: study-screw-lead
description: Screw diameters and lead for both axes, both clock pairs, DSC off/on
base: hembrug100.yaml
variables:
  - name: z_diameter
    field: axes.z.screw.diameter
    values: [16 mm, 20 mm, 25 mm, 32 mm, 40 mm, 50 mm]
  - name: x_diameter
    field: axes.x.screw.diameter
    values: [16 mm, 20 mm, 25 mm, 32 mm, 40 mm, 50 mm]
  - name: lead
    field: axes.z.screw.lead
    values: [5 mm, 6 mm, 8 mm, 10 mm, 12 mm, 16 mm, 20 mm]
  - name: clocks
    field: [axes.z.drive, axes.x.drive]
    values:
      - {position_clock: 500 Hz, speed_clock: 8 kHz}
      - {position_clock: 1 kHz, speed_clock: 16 kHz}
  - name: dsc
    field: [axes.z.drive.dsc, axes.x.drive.dsc]
    values: [false, true]
couplings:
  - equal: [axes.z.screw.lead, axes.x.screw.lead]
pareto:
  objective: screw_diameter_sum_mm   # a cost proxy: less screw is cheaper
  sense: min
