# Thesis ch. 4: z screw 40 mm, x screw reduced to 20 mm, both leads 8 mm (Table 4.1 row x 20-8).
extends: hembrug100.yaml
name: hembrug100-z40-8-x20-8
description: z 40 mm / 8 mm, x 20 mm / 8 mm (thesis Table 4.1)
axes:
  z:
    screw: {diameter: 40 mm, lead: 8 mm}
  x:
    screw: {diameter: 20 mm, lead: 8 mm}
