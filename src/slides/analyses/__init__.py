"""Analyses of an evaluated axis (``MachineResult.axes[name]``): disturbance rejection,
tool versus slide, chatter lobes, spindle speeds, eccentric-turning tracking."""
