# Measurements of the Hembrug 100 cross-slide, from M. P. Vermeulen, "Dynamics of a machine
# tool cross-slide", M.Sc. thesis, TU Delft, 2020, chapter 3 and Appendix A. See README.md
# here for where each file comes from, what its columns mean and the known caveats.
#
# The thesis prints its measured FRFs only as figures (3.3-3.10, 3.14-3.19), so no FRF
# curves ship here: `frfs` is empty, and the real data are spectrum peaks and mode
# frequencies. Schema: slides.model.measurements (paths are relative to this file).
kind: measurements
name: hembrug100
description: >-
  Hembrug 100 shaker tests (thesis Appendix A: motor as shaker, accelerometers at the
  slide near the nut and at the tool tip, positions A-I of Table 3.2) and the measured
  torsional modes of Table 3.3.
machine: ../../hembrug100-measured.yaml

# Not printed in the thesis: chosen to hold every position of Table 3.2 (x 20-190 mm,
# z 160-480 mm) within the screws' effective lengths (Table 2.3: x 0.3 m, z 0.5 m).
travel:
  x: [0 mm, 200 mm]
  z: [0 mm, 500 mm]

frfs: []

peak_tables:
  - id: appendix_a
    file: appendix_a_peaks.csv
    # One row per (measurement, peak). Series 1-8 of Table 3.1 (series 6 found no peaks,
    # measurement 7B has no data); positions A-I of Table 3.2.
    input: motor_torque                    # the servomotor used as shaker (eq. 3.1)
    response: acceleration                 # accelerometers
    amplitude_unit: (mm/s^2)/(N*m)         # peak of the acceleration spectrum / torque spectrum
    position_unit: mm
    frequency_unit: Hz
    columns:
      series: series                       # 1-8, Table 3.1
      measurement: measurement             # series number + position letter, e.g. 5C
      excitation_motor: excitation_motor   # x or z: the excited axis
      measurement_point: measurement_point # x_slide_near_nut, z_slide_near_nut, tool_tip
      direction: direction                 # accelerometer direction x, y or z
      position: position                   # A-I, Table 3.2
      x_position: x_position_mm            # absolute x-slide position [mm]
      z_position: z_position_mm            # absolute z-slide position [mm]
      frequency: frequency_hz              # peak frequency [Hz]
      amplitude: amplitude_mm_s2_per_Nm    # peak amplitude [(mm/s^2)/(N m)]
    points:
      x_slide_near_nut: slide
      z_slide_near_nut: slide
      tool_tip: tool
    notes: >-
      Thesis Appendix A (Tables A.1-A.8). Amplitudes are accelerations per unit motor
      torque, read at the peaks of the two spectra; they are magnitudes only (no phase).

mode_tables:
  - id: table_3_3
    file: table_3_3_torsional_modes.csv
    frequency_unit: Hz
    columns:
      mode: mode                     # torsional_1, torsional_2
      axis: axis                     # x or z
      frequency: experimental_hz     # measured [Hz]
      predicted: theoretical_hz      # eq. 2.2 first-order estimate [Hz]
    notes: >-
      Thesis Table 3.3. The error_percent column is not read: z torsional_1 uses the
      theoretical value as basis, the other rows the experimental one (README.md).
