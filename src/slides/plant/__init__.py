"""The one structural plant of an axis: mechanics, the drive spec, its FRFs, the loop blocks.

* :mod:`.mechanics` -- lumped two-mass parameters from the design (:class:`AxisMechanics`);
* :mod:`.spec` -- what the plant is built from (:class:`DriveSpec`), edited by effects;
* :mod:`.structural` -- the plant (:class:`Plant`): one multi-input, multi-output
  frequency response, its poles and the two-mass rational view;
* :mod:`.loop` -- the gain-independent blocks of the cascade (:class:`LoopBlocks`).
"""
