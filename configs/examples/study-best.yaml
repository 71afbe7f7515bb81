# The study's best design (results/study-screw-lead/ranking.md, rank 1: case 00715) as a
# design file, with its tolerances: the README's and docs' `slides run --robust` and
# `slides explain --robust` example (kept out of `configs/*.yaml`, so the main sweep does
# not rank it twice). z 40-10, x 20-10, 1000 Hz / 16 kHz, DSC on.
extends: ../hembrug100.yaml
name: study-best
description: z 40-10, x 20-10, 1000/16000 Hz DSC (study-screw-lead rank 1)
axes:
  z:
    screw: {diameter: 40 mm, lead: 10 mm}
    drive: {position_clock: 1 kHz, speed_clock: 16 kHz, dsc: true}
  x:
    screw: {diameter: 20 mm, lead: 10 mm}
    drive: {position_clock: 1 kHz, speed_clock: 16 kHz, dsc: true}
# What a builder buys varies: the bands of slides run --robust (the documented defaults
# of slides.model.tolerances for the same fields, written out; `tolerances: none` turns
# them off)
tolerances:
  axes.*.stiffness.nut.stiffness: {minus: 20 %, plus: 10 %, source: "ball-nut rigidity ~ preload^(1/3) (THK/NSK): preload halved by wear"}
  axes.*.masses.slide: 3 %
  axes.z.stiffness.damping_per_nut_stiffness: 30 %
  axes.*.drive.position_feedback_delay: {minus: 0 %, plus: 10 %}
