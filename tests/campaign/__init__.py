"""Independent hidden-effect data for ``slides diagnose``: a yardstick, not a fitting aid.

This package makes measured-looking FRF sets of machines whose truth is known, to score
``slides diagnose configs/hembrug100.yaml MANIFEST --json`` on many of them (the campaign
of docs/diagnose.md). It imports **nothing** from ``slides`` (test_generator.py checks
that on the source) and shares no code or structure with the library's models: plain
numpy/scipy, own matrices, own noise model.

Modules
-------
design
    The measured machine's design values, copied from configs/hembrug100.yaml (z and
    x axes, thesis Table 2.3), and the design's two-mass model written by hand (only the
    generator's tests use it).
truth
    Truth models in physical coordinates: a ``lumped`` structure (rotor -- coupling --
    rigid screw -- axial screw DOF on its support -- nut contact -- slide -- tool) and a
    ``distributed`` one (40-120 torsional and 40-120 axial consistent-mass finite
    elements, the nut interpolated at its true position, bearings as springs); four
    damping forms (modal, Rayleigh, hysteretic, discrete dashpots); hidden physics the
    library has an effect for (delay, torsion, nut span, tool mode, viscous friction, a
    fixed-fixed screw with a thrust bearing at each end, the slide rocking on its
    guideways seen through offset sensors) and physics it has none for (encoder-head
    bracket, motor mount).
cases
    Case classes with the effect(s) a right diagnosis names, randomised real-machine
    ranges and a deterministic plan stratified over classes, structures, damping forms,
    sub-types, axes and measurement styles; the speed benchmark's 12-FRF sets
    (``speed_plan``).
measure
    The H1-estimator noise model (1-5 % with a floor near anti-resonances, coherence
    from the estimator itself), frequency grids (log 150-500 or linear 400-800 points,
    5-20 Hz to 2-4 kHz); a lab-style time-domain H1 (periodic random torque, the
    response through the truth's FRF, input and output noise on every channel,
    Welch-averaged H1 and coherence from scipy.signal on 800 or 1600 analyser lines);
    and a case written as CSVs + manifest.yaml + truth.json.
score, run
    Verdicts (effect named, settings, never worse), confusion matrix, goal and speed
    figures from diagnose's JSON; the subprocess
    runner (tests/benchmarks/diagnose_campaign.py is the command line).

The nominal part of every truth (what its hidden effect does not touch) is the design
itself -- masses, total inertia, chain stiffness and nut damping -- so that running the
design file on the data is fair; ``nominal_spread`` (default 0) or a robust case's
``spread`` (default 3 %) perturbs those values for a separate figure. What differs by
construction is the structure: the extra DOFs, the discretisation and interpolation of
the nut (distributed: up to a 0.2 % shift of the axial mode with 40 elements), the
damping form of every hidden mode, the sensors' positions on the mode shapes.
"""
