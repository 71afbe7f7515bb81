# Thesis ch. 4: z screw 40 mm, both leads 8 mm, x screw 32 mm (Table 4.1 rows z 40-8, x 32-8).
# The thesis's recommended design runs this at 1000 Hz / 16 kHz with DSC.
extends: hembrug100.yaml
name: hembrug100-z40-8-x32-8
description: z 40 mm / 8 mm, x 32 mm / 8 mm (thesis Table 4.1)
axes:
  z:
    screw: {diameter: 40 mm, lead: 8 mm}
  x:
    screw: {lead: 8 mm}
