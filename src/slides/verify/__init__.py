"""Independent checks of the frequency-domain closed loop (time domain, python-control).

* :mod:`slides.verify.timesim`: multirate time-domain simulation of the sampled
  P-PI cascade driving the continuous two-mass plant, with a stepped-sine
  identification of the closed-loop position FRF;
* :mod:`slides.verify.peer`: the same loop assembled from python-control objects,
  every dead time replaced by a Padé approximant.

Neither module uses :mod:`slides.stages.closed_loop`'s transfer functions or the
plant's :class:`~slides.physics.lti.Rational` objects: both rebuild the loop from
the physical parameters, so agreement is evidence and not an identity.
"""
