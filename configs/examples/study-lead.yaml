# A small study for the README's `slides search` example (kept out of `configs/*.yaml`,
# so the main sweep does not rank it): the lead of both screws, the rest the baseline.
kind: study
name: example-lead
description: Screw lead of both axes (README example for slides search)
base: ../hembrug100.yaml
variables:
  - name: lead
    field: axes.z.screw.lead
    values: [5 mm, 6 mm, 8 mm, 10 mm, 12 mm]
couplings:
  - equal: [axes.z.screw.lead, axes.x.screw.lead]
search: {popsize: 2, maxiter: 3, seed: 0}
