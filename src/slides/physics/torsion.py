"""Torsion of a ball-screw drive train: motor, coupling, screw shaft, nut through the lead.

The screw is a uniform circular shaft (thesis §2.1.3 treats it as one, but eq. 2.2 is
dimensionally wrong, see :func:`slides.physics.screw.torsional_frequency_eq_2_2`). These
functions give the textbook results it should have used and the finite-element
matrices of the coupled drive train.

Coordinates are "angle-equivalent": rotations in rad, translations ``x`` carried as
``x * 2 pi / l`` (``l`` the lead), masses as ``m (l / 2 pi)^2`` and axial stiffnesses as
``k (l / 2 pi)^2``. The rigid-body mode is then ``(1, ..., 1)``, which
:func:`slides.physics.structure.floating_receptances` relies on.
"""

from __future__ import annotations

import numpy as np


def polar_moment(diameter):
    """Polar second moment of area of a solid circular shaft, pi d^4 / 32 [m^4].

    Parameters
    ----------
    diameter : array_like
        Shaft diameter [m].

    Examples
    --------
    >>> round(float(polar_moment(0.032)) * 1e8, 3)
    10.294
    """
    return np.pi * np.asarray(diameter, float) ** 4 / 32


def torsional_wave_speed(shear_modulus, density):
    """Speed of torsional waves in a circular shaft, sqrt(G / rho) [m/s].

    Parameters
    ----------
    shear_modulus : array_like
        Shear modulus G [Pa].
    density : array_like
        Density rho [kg/m^3].

    Notes
    -----
    From the shaft equation ``rho Ip d2theta/dt2 = G Ip d2theta/dx2`` (any text on
    continuous systems, e.g. Rao, *Mechanical Vibrations*); independent of the diameter.

    Examples
    --------
    >>> round(float(torsional_wave_speed(80e9, 7850)))
    3192
    """
    return np.sqrt(np.asarray(shear_modulus, float) / np.asarray(density, float))


def clamped_free_frequencies(shear_modulus, density, length, mode=1):
    """Torsional eigenfrequencies of a clamped-free uniform shaft [Hz].

    Parameters
    ----------
    shear_modulus : array_like
        Shear modulus G [Pa].
    density : array_like
        Density rho [kg/m^3].
    length : array_like
        Shaft length L [m].
    mode : array_like of int
        Mode number i = 1, 2, ...

    Notes
    -----
    ``f_i = (2 i - 1) / (4 L) sqrt(G / rho)`` with mode shapes
    ``sin((i - 1/2) pi x / L)``, which are thesis eq. 2.3. This is what eq. 2.2 should
    read; its modes are spaced 1 : 3 : 5, not 1 : 2 (textbook clamped-free shaft, e.g.
    Rao, *Mechanical Vibrations*, torsional vibration of shafts).

    Examples
    --------
    >>> [round(float(f)) for f in clamped_free_frequencies(80e9, 7850, 0.72, [1, 2])]
    [1108, 3325]
    """
    i = np.asarray(mode)
    return (
        (2 * i - 1) / (4 * np.asarray(length, float)) * torsional_wave_speed(shear_modulus, density)
    )


def shaft_matrices(torsional_rigidity, inertia_per_length, element_lengths, *, mass="mixed"):
    """Stiffness and inertia matrices of a shaft made of two-node torsion elements.

    Parameters
    ----------
    torsional_rigidity : float
        G Ip [N m^2].
    inertia_per_length : float
        rho Ip [kg m].
    element_lengths : array_like, shape (n,)
        Lengths of the elements from one end to the other [m].
    mass : {"mixed", "consistent", "lumped"}
        Inertia matrix of an element: lumped ``rho Ip l / 2 (1, 1)``, consistent
        ``rho Ip l / 6 [[2, 1], [1, 2]]``, or their average.

    Returns
    -------
    k, m : ndarray, shape (n + 1, n + 1)
        Stiffness [N m/rad] and inertia [kg m^2] matrices.

    Notes
    -----
    Element stiffness ``G Ip / l [[1, -1], [-1, 1]]``. Lumped inertia underestimates and
    consistent inertia overestimates the stiffness-to-inertia ratio; their average
    ("mixed") cancels the leading dispersion error, so a mode with wavenumber
    ``beta`` and element length ``h`` is off by ``-(beta h)^4 / 480`` instead of
    ``+-(beta h)^2 / 24`` (dispersion analysis of the 1-D wave equation: the discrete
    relation is ``w^2 = (2 c^2 / h^2)(1 - cos bh) 6 / (5 + cos bh)``; the tests check the
    h^4 convergence).

    Examples
    --------
    >>> k, m = shaft_matrices(8235.0, 8.08e-4, [0.36, 0.36])
    >>> round(float(m.sum()), 6)  # total inertia rho Ip L
    0.000582
    >>> bool(np.allclose(k @ np.ones(3), 0.0))
    True
    """
    h = np.asarray(element_lengths, float)
    n = h.size
    k = np.zeros((n + 1, n + 1))
    m = np.zeros((n + 1, n + 1))
    if mass == "lumped":
        me = np.array([[0.5, 0.0], [0.0, 0.5]])
    elif mass == "consistent":
        me = np.array([[2.0, 1.0], [1.0, 2.0]]) / 6
    elif mass == "mixed":
        me = 0.5 * (np.array([[0.5, 0.0], [0.0, 0.5]]) + np.array([[2.0, 1.0], [1.0, 2.0]]) / 6)
    else:
        raise ValueError(f"mass must be 'mixed', 'consistent' or 'lumped', got {mass!r}")
    ke = np.array([[1.0, -1.0], [-1.0, 1.0]])
    for e, le in enumerate(h):
        sl = slice(e, e + 2)
        k[sl, sl] += torsional_rigidity / le * ke
        m[sl, sl] += inertia_per_length * le * me
    return k, m


def shaft_elements(length, nut_position, elements):
    """Element lengths of a screw meshed with a node at the nut [m], and the nut's node.

    Parameters
    ----------
    length : float
        Screw (shaft) length [m].
    nut_position : float
        Distance of the nut from the driven end, ``0 <= a <= L`` [m].
    elements : int
        Number of elements (at least 2).

    Returns
    -------
    lengths : ndarray
        Element lengths, the segment 0..a and a..L meshed uniformly.
    nut_node : int
        Index of the shaft node at the nut (0 = driven end).

    Examples
    --------
    >>> h, i = shaft_elements(0.72, 0.18, 8)
    >>> i, [round(float(x), 3) for x in h[:3]]
    (2, [0.09, 0.09, 0.09])
    """
    a = float(nut_position)
    if not 0.0 <= a <= length:
        raise ValueError(f"nut position {a:g} m is outside the screw (0..{length:g} m)")
    if elements < 2:
        raise ValueError("the screw needs at least 2 elements")
    n1 = int(round(elements * a / length))
    if 0.0 < a < length:
        n1 = min(max(n1, 1), elements - 1)
    n2 = elements - n1
    h = np.r_[np.full(n1, a / n1 if n1 else 0.0), np.full(n2, (length - a) / n2 if n2 else 0.0)]
    return h[h > 0], n1


def coupled_drive_matrices(
    *,
    motor_inertia,
    screw_side_inertia,
    coupling_stiffness,
    torsional_rigidity,
    inertia_per_length,
    element_lengths,
    nut_node,
    nut_mass,
    axial_stiffness,
    axial_damping,
    lead,
    damping_ratio,
    motor_viscous=0.0,
    nut_restraint=0.0,
):
    """Matrices of the drive-train substructure A: motor, coupling, screw shaft, nut.

    Parameters
    ----------
    motor_inertia : float
        Rotor plus the motor-side coupling hub [kg m^2].
    screw_side_inertia : float
        Inertia lumped at the screw's driven end (screw-side hub, bearing inner rings,
        locknut) [kg m^2].
    coupling_stiffness : float
        Torsional stiffness of the coupling [N m/rad].
    torsional_rigidity, inertia_per_length : float
        G Ip [N m^2] and rho Ip [kg m] of the screw.
    element_lengths : array_like
        Screw elements from the driven end [m] (see :func:`shaft_elements`).
    nut_node : int
        Shaft node at the nut.
    nut_mass : float
        Translating nut mass m2a [kg].
    axial_stiffness, axial_damping : float
        Axial chain k [N/m] and nut damping c [N s/m] between the screw's kinematic
        nut position ``theta_nut l / 2 pi`` and the nut.
    lead : float
        Screw lead l [m].
    damping_ratio : float
        Modal damping ratio of the torsional modes [-] (applied to the free motor +
        coupling + screw substructure, see :func:`~slides.physics.structure.modal_damping_matrix`).
    motor_viscous : float, optional
        Viscous friction on the motor side, translational equivalent b1 [N s/m]
        (thesis fig. 1.18).
    nut_restraint : float, optional
        Torsional restraint of the screw by the nut beyond the chain [N m/rad]: a spring
        between the screw node at the nut and the nut, in parallel with
        ``k (l / 2 pi)^2`` (see Notes); 0, the default, leaves the matrices unchanged.

    Returns
    -------
    dict
        ``mass, stiffness, damping_relative, damping_absolute`` (angle-equivalent
        coordinates: motor, shaft nodes 0..n, nut), and the indices ``motor``, ``nut``.

    Notes
    -----
    The nut couples to the screw through the lead: the chain force is
    ``F = (k + c s)(theta_a l / 2 pi - x_n)`` and it loads the screw with the torque
    ``F l / 2 pi``, so in angle-equivalent coordinates the chain is a torsional spring
    ``k (l / 2 pi)^2`` between the screw node at the nut and the nut. With the slide
    attached and held by its inertia this is the rotational impedance
    ``(l / 2 pi)^2 (k + c s) m2 s^2 / (m2 s^2 + c s + k)`` of the brief. A rigid coupling
    and a rigid screw collapse the model to the two-mass substructure A of eq. 2.8/2.9.

    The nut restrains the screw's rotation only through the lead (a helical joint: the
    screw turns freely while the nut follows it), so any restraint there (the
    pre-rolling stiffness of its ball contacts) acts on the same relative motion
    ``theta_a l / 2 pi - x_n`` as the chain: ``nut_restraint`` is a torsional spring in
    parallel with ``k (l / 2 pi)^2``. The drive keeps its rigid-body mode (a spring to
    the frame would stop the screw turning, and
    :func:`~slides.physics.structure.floating_receptances` needs ``K e = 0``); above the
    axial mode the slide is held by its inertia and the restraint grounds the screw at
    the nut; below it the restraint stiffens the chain by ``nut_restraint (2 pi / l)^2``.

    Examples
    --------
    >>> h, i = shaft_elements(0.72, 0.36, 4)
    >>> d = coupled_drive_matrices(motor_inertia=7e-4, screw_side_inertia=5e-5,
    ...     coupling_stiffness=2e4, torsional_rigidity=8235.0, inertia_per_length=8.08e-4,
    ...     element_lengths=h, nut_node=i, nut_mass=1.0, axial_stiffness=1.6e8,
    ...     axial_damping=1.5e4, lead=0.006, damping_ratio=0.02)
    >>> d["mass"].shape, d["motor"], d["nut"]
    ((7, 7), 0, 6)
    """
    from slides.physics.structure import modal_damping_matrix

    ks, ms = shaft_matrices(torsional_rigidity, inertia_per_length, element_lengths)
    ns = ks.shape[0]
    n = ns + 2  # motor, shaft nodes, nut
    m = np.zeros((n, n))
    k = np.zeros((n, n))
    m[0, 0] = motor_inertia
    m[1:-1, 1:-1] = ms
    m[1, 1] += screw_side_inertia
    k[1:-1, 1:-1] = ks
    kc = coupling_stiffness * np.array([[1.0, -1.0], [-1.0, 1.0]])
    k[0:2, 0:2] += kc
    # torsional substructure (motor + coupling + screw, no nut): its modes get damping_ratio
    c_rel = np.zeros((n, n))
    c_rel[:-1, :-1] = modal_damping_matrix(m[:-1, :-1], k[:-1, :-1], damping_ratio)
    r2 = (lead / (2 * np.pi)) ** 2
    a, b = 1 + nut_node, n - 1
    m[b, b] = nut_mass * r2
    pair = np.array([[1.0, -1.0], [-1.0, 1.0]])
    idx = np.ix_([a, b], [a, b])
    k[idx] += axial_stiffness * r2 * pair
    if nut_restraint:
        k[idx] += nut_restraint * pair
    c_rel[idx] += axial_damping * r2 * pair
    c_abs = np.zeros((n, n))
    c_abs[0, 0] = motor_viscous * r2
    return {
        "mass": m,
        "stiffness": k,
        "damping_relative": c_rel,
        "damping_absolute": c_abs,
        "motor": 0,
        "nut": b,
    }


def rigid_drive_matrices(
    *, inertia, nut_mass, axial_stiffness, axial_damping, lead, motor_viscous=0.0
):
    """Matrices of the two-mass substructure A (eq. 2.8/2.9), angle-equivalent coordinates.

    Parameters
    ----------
    inertia : float
        Total rotary inertia (rotor, coupling, screw), m1 (l / 2 pi)^2 [kg m^2].
    nut_mass : float
        Translating nut mass m2a [kg].
    axial_stiffness, axial_damping : float
        Axial chain k [N/m] and nut damping c [N s/m].
    lead : float
        Screw lead [m].
    motor_viscous : float, optional
        Viscous friction b1 on the motor side, translational equivalent [N s/m].

    Returns
    -------
    dict
        As :func:`coupled_drive_matrices`, with coordinates (motor, nut).

    Examples
    --------
    >>> d = rigid_drive_matrices(inertia=1.368e-3, nut_mass=1.0, axial_stiffness=1.6e8,
    ...     axial_damping=1.5e4, lead=0.006)
    >>> d["mass"].shape
    (2, 2)
    """
    r2 = (lead / (2 * np.pi)) ** 2
    pair = np.array([[1.0, -1.0], [-1.0, 1.0]])
    return {
        "mass": np.diag([inertia, nut_mass * r2]),
        "stiffness": axial_stiffness * r2 * pair,
        "damping_relative": axial_damping * r2 * pair,
        "damping_absolute": np.diag([motor_viscous * r2, 0.0]),
        "motor": 0,
        "nut": 1,
    }


def coupled_shaft_frequency_residual(
    omega,
    motor_inertia,
    coupling_stiffness,
    screw_side_inertia,
    torsional_rigidity,
    wave_speed,
    length,
):
    """Frequency equation of motor - coupling - hub - free-ended uniform shaft [N m].

    Parameters
    ----------
    omega : array_like
        Angular frequency [rad/s].
    motor_inertia : float
        J_m [kg m^2].
    coupling_stiffness : float
        k_c [N m/rad].
    screw_side_inertia : float
        J_b, lumped at the shaft's driven end [kg m^2].
    torsional_rigidity : float
        G Ip [N m^2].
    wave_speed : float
        sqrt(G / rho) [m/s].
    length : float
        Shaft length L [m].

    Returns
    -------
    ndarray
        ``(k_c - w^2 J_m)(w^2 J_b cos bL + G Ip b sin bL) + k_c w^2 J_m cos bL`` with
        ``b = w / c``; its positive roots are the torsional eigenfrequencies.

    Notes
    -----
    Exact continuous solution: the free end gives ``theta(x) = cos(b (L - x))``; the
    hub balances ``-w^2 J_b theta(0) = k_c (theta_m - theta(0)) + G Ip theta'(0)`` and the
    motor ``-w^2 J_m theta_m = k_c (theta(0) - theta_m)``. Limits: ``J_m, k_c -> inf``
    gives the clamped-free shaft (``cos bL = 0``), ``J_m = J_b = 0`` the free-free shaft
    (``sin bL = 0``). The nut and slide are left out (their rotational stiffness
    ``k (l / 2 pi)^2`` is ~1 % of the screw's), so this is an independent check of the
    finite-element model, not a replacement.

    Examples
    --------
    >>> w = 2 * np.pi * 3192.0 / (2 * 0.72)  # free-free shaft, first elastic mode
    >>> bool(abs(coupled_shaft_frequency_residual(w, 0.0, 2e4, 0.0, 8235.0, 3192.0, 0.72)) < 1e-6)
    True
    """
    w = np.asarray(omega, float)
    b = w / wave_speed
    cl, sl = np.cos(b * length), np.sin(b * length)
    hub = w**2 * screw_side_inertia * cl + torsional_rigidity * b * sl
    return (
        coupling_stiffness - w**2 * motor_inertia
    ) * hub + coupling_stiffness * w**2 * motor_inertia * cl


def coupled_shaft_frequencies(
    motor_inertia,
    coupling_stiffness,
    screw_side_inertia,
    torsional_rigidity,
    wave_speed,
    length,
    *,
    modes=2,
    f_max=2e4,
):
    """First ``modes`` roots of :func:`coupled_shaft_frequency_residual` [Hz].

    Parameters
    ----------
    motor_inertia, coupling_stiffness, screw_side_inertia, torsional_rigidity, wave_speed, length
        As in :func:`coupled_shaft_frequency_residual`.
    modes : int
        Number of elastic modes to return.
    f_max : float
        Search limit [Hz].

    Returns
    -------
    ndarray
        Eigenfrequencies [Hz], ascending (fewer if ``f_max`` is reached).

    Examples
    --------
    >>> f = coupled_shaft_frequencies(1e9, 1e20, 0.0, 8235.0, 3192.0, 0.72)  # clamped-free
    >>> [round(float(x)) for x in f]
    [1108, 3325]
    """
    from scipy.optimize import brentq

    args = (
        motor_inertia,
        coupling_stiffness,
        screw_side_inertia,
        torsional_rigidity,
        wave_speed,
        length,
    )
    w = 2 * np.pi * np.linspace(1.0, f_max, 40001)
    r = coupled_shaft_frequency_residual(w, *args)
    out = []
    for i in np.flatnonzero(np.sign(r[:-1]) != np.sign(r[1:])):
        root = brentq(coupled_shaft_frequency_residual, w[i], w[i + 1], args=args, xtol=1e-10)
        # the equation was multiplied by (k_c - w^2 J_m); its sign changes only at roots
        out.append(root / (2 * np.pi))
        if len(out) == modes:
            break
    return np.array(out)


#: Metal bellows couplings with clamping hubs for the journals of 25-40 mm screws:
#: ``(size, rated torque T_KN [N m], bore range [m], torsional stiffness C_T [N m/rad],
#: moment of inertia J of the whole coupling [kg m^2])``. Source: RINGFEDER Tech Paper
#: "Metal Bellows Couplings RINGFEDER GWB AKN" (clamping hubs, short length), EN 08.2019,
#: www.ringfeder.com; J is the catalogue's, "calculated with reference to the largest bore
#: size" (a smaller bore leaves more hub material: J a little larger). Sizes 80 and 150
#: share one body (bores to 42 mm); from size 200 the hubs take only >= 22 mm and are
#: rated >= 10 x the peak torque of the Hembrug motors, so the table stops at 150. The
#: thesis's drives use bellows couplings (§1.7, fig. 1.17); R+W's BK2 series has the same
#: sizes and inertias of the same order.
BELLOWS_COUPLINGS = (
    (18, 22.0, (0.008, 0.026), 8.0e3, 0.05e-3),
    (30, 36.0, (0.010, 0.030), 35.0e3, 0.11e-3),
    (60, 75.0, (0.012, 0.035), 75.0e3, 0.29e-3),
    (80, 95.0, (0.014, 0.042), 130.0e3, 0.87e-3),
    (150, 180.0, (0.014, 0.042), 150.0e3, 0.87e-3),
)
BELLOWS_COUPLINGS_SOURCE = "RINGFEDER GWB AKN metal bellows couplings, Tech Paper EN 08.2019"


def bellows_hub_inertia_range(peak_torque=0.0):
    """Screw-side share of a catalogue bellows coupling's inertia that carries ``peak_torque`` [kg m^2].

    Parameters
    ----------
    peak_torque : float
        The motor's peak torque [N m]; sizes rated below it are left out (0: all sizes).

    Returns
    -------
    (float, float)
        Half the smallest and half the largest whole-coupling inertia J of the sizes in
        :data:`BELLOWS_COUPLINGS` rated for ``peak_torque``.

    Notes
    -----
    A bellows coupling is two hubs joined by a thin bellows, symmetric about the
    bellows, so the screw-side hub and half the bellows carry half its J. The bearing
    inner rings, a locknut and the journal add to this at the screw's driven end, so the
    lower end is a floor for the hub alone.

    Examples
    --------
    >>> [round(j * 1e6) for j in bellows_hub_inertia_range(24.0)]  # a 24 N m motor
    [55, 435]
    """
    j = [c[4] for c in BELLOWS_COUPLINGS if c[1] >= peak_torque]
    if not j:
        raise ValueError(
            f"no catalogue bellows coupling carries {peak_torque:g} N m "
            f"(up to {BELLOWS_COUPLINGS[-1][1]:g} N m)"
        )
    return 0.5 * min(j), 0.5 * max(j)


def nut_restraint_bound(axial_stiffness, lead, *, axial_shift=0.05):
    """Largest torsional restraint at the nut that moves the axial mode by ``axial_shift`` [N m/rad].

    Parameters
    ----------
    axial_stiffness : float
        Axial chain k [N/m] (eq. 1.31).
    lead : float
        Screw lead l [m].
    axial_shift : float
        Allowed relative rise of the axial (two-mass) resonance [-].

    Notes
    -----
    The nut restrains the screw's rotation only through the lead, in parallel with the
    chain (:func:`coupled_drive_matrices`), so a restraint ``k_r`` stiffens the chain to
    ``k + k_r (2 pi / l)^2`` and raises the resonance of eq. 1.33 by
    ``sqrt(1 + k_r / (k (l / 2 pi)^2))``; the bound is
    ``((1 + axial_shift)^2 - 1) k (l / 2 pi)^2``. Looser physical bounds agree in
    direction: the pre-rolling (tangential) stiffness of a ball contact is below its
    normal stiffness (Mindlin, J. Appl. Mech. 16, 1949: ``2 (1 - nu) / (2 - nu)`` ~ 0.82),
    so ``k_r < 0.82 k_nut (l / 2 pi)^2``.

    Examples
    --------
    >>> round(float(nut_restraint_bound(1.6e8, 0.006)), 1)  # the Hembrug chain, +5 %
    15.0
    """
    r2 = (np.asarray(lead, float) / (2 * np.pi)) ** 2
    return ((1.0 + axial_shift) ** 2 - 1.0) * np.asarray(axial_stiffness, float) * r2


def drive_modes(
    *,
    motor_inertia,
    screw_side_inertia,
    coupling_stiffness,
    torsional_rigidity,
    inertia_per_length,
    element_lengths,
    pin_node=None,
    pin_stiffness=0.0,
):
    """Torsional modes of motor, coupling and screw, the nut and slide left out.

    Parameters
    ----------
    motor_inertia, screw_side_inertia, coupling_stiffness, torsional_rigidity, inertia_per_length, element_lengths
        As in :func:`coupled_drive_matrices`.
    pin_node : int, optional
        Shaft node (0 = driven end) tied to the frame by ``pin_stiffness``.
    pin_stiffness : float
        Torsional spring from ``pin_node`` to the frame [N m/rad]: a thought experiment
        of a nut that pins the screw (a real nut does not, see
        :func:`coupled_drive_matrices`).

    Returns
    -------
    frequencies : ndarray
        Eigenfrequencies [Hz], ascending (the first 0 for the free drive).
    shapes : ndarray, shape (n + 2, modes)
        Mode shapes, rows: motor, then the shaft nodes from the driven end.

    Notes
    -----
    The nut's chain ``k (l / 2 pi)^2`` is ~2 % of the screw's ``G Ip / L`` on the Hembrug
    axes and moves these modes by < 0.3 % (tests/effects/test_torsion.py), so the free
    drive's shapes are the shapes of the plant's torsional modes.

    Examples
    --------
    >>> h = np.full(8, 0.09)
    >>> f, v = drive_modes(motor_inertia=7e-4, screw_side_inertia=5e-5,
    ...     coupling_stiffness=2e4, torsional_rigidity=5568.0, inertia_per_length=8.08e-4,
    ...     element_lengths=h)
    >>> v.shape, bool(abs(f[0]) < 1e-3)
    ((10, 10), True)
    """
    from scipy.linalg import eigh

    ks, ms = shaft_matrices(torsional_rigidity, inertia_per_length, element_lengths)
    n = ks.shape[0] + 1
    k = np.zeros((n, n))
    m = np.zeros((n, n))
    k[1:, 1:] = ks
    m[1:, 1:] = ms
    m[0, 0] = motor_inertia
    m[1, 1] += screw_side_inertia
    k[0:2, 0:2] += coupling_stiffness * np.array([[1.0, -1.0], [-1.0, 1.0]])
    if pin_node is not None:
        k[1 + pin_node, 1 + pin_node] += pin_stiffness
    w2, v = eigh(k, m)
    return np.sqrt(np.clip(w2, 0.0, None)) / (2 * np.pi), v
