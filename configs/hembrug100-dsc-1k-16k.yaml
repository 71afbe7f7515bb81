# The thesis's recommended drive settings on the baseline screws: 1000 Hz / 16 kHz with DSC.
extends: hembrug100.yaml
name: hembrug100-dsc-1k-16k
description: baseline screws, 1000 Hz / 16 kHz, DSC on
axes:
  z:
    drive: {position_clock: 1 kHz, speed_clock: 16 kHz, dsc: true}
  x:
    drive: {position_clock: 1 kHz, speed_clock: 16 kHz, dsc: true}
