# The Hembrug 100 as measured in thesis chapter 3: the baseline design (32 mm / 6 mm screws
# on both axes, 500 Hz position clock / 8 kHz speed clock, no DSC; Table 2.3).
# Its measurements: configs/measurements/hembrug100/manifest.yaml (Appendix A shaker-test
# peaks at positions A-I, Table 3.3 torsional modes; see the README there).
# Effects stay at their defaults (none) so that `slides compare` starts from the thesis model.
extends: hembrug100.yaml
name: hembrug100-measured
description: Hembrug 100 as measured (thesis ch. 3); data in configs/measurements/hembrug100/
