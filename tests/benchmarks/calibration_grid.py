"""Global calibration grid for Table 4.1 (a script, not a test).

The thesis prints neither the current-loop bandwidth, the position-feedback delay nor
its tuning limits. This script evaluates the 40 cells for a grid of *global* settings
(the same for every cell) and prints the mean absolute error against the thesis and
whether the best configurations match, so the defaults in slides.model.design can be
judged against the alternatives. Run: ``python tests/benchmarks/calibration_grid.py``.
"""

from __future__ import annotations


def main() -> None:
    import itertools
    import sys
    import time
    from concurrent.futures import ProcessPoolExecutor

    grid = list(
        itertools.product(
            (500.0, 1000.0, 2000.0),  # current-loop bandwidth [Hz]
            (1.0e-3, 1.5e-3, 2.0e-3),  # position-feedback delay [s]
            ((40, 6, 3.0), (50, 6, 1.0), (60, 6, 0.5)),  # PM [deg], GM [dB], peak [dB]
        )
    )
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=2) as ex:
        results = list(ex.map(_one, grid))
    print(f"{len(grid)} global settings in {time.perf_counter() - t0:.0f} s\n")
    print(f"{'current bw':>10} {'fb delay':>8} {'PM/GM/peak':>12} {'MAE Hz':>7}  best z / best x")
    for (bw, delay, lim), (mae, bz, bx) in sorted(
        zip(grid, results, strict=True), key=lambda p: p[1][0]
    ):
        print(
            f"{bw:8.0f}Hz {delay * 1e3:6.1f}ms {lim[0]:>4}/{lim[1]}/{lim[2]:<4} {mae:7.1f}  {bz} / {bx}"
        )
    sys.stdout.flush()


def _one(setting):
    from slides import table41
    from slides.io.table41 import compute_files
    from slides.model.design import Machine

    bw, delay, (pm, gm, peak) = setting

    def transform(m):
        d = m.model_dump()
        for ax in ("x", "z"):
            d["axes"][ax]["drive"]["current_loop"]["bandwidth"] = bw
            d["axes"][ax]["drive"]["position_feedback_delay"] = delay
        d["tuning"].update(
            speed_phase_margin_deg=pm,
            position_phase_margin_deg=pm,
            gain_margin_db=gm,
            max_peak_db=peak,
        )
        return Machine.model_validate(d)

    rows = compute_files("configs", transform=transform)
    bz, bx = table41.best(rows, "z"), table41.best(rows, "x")

    def tag(r):
        return f"{r.diameter_mm}-{r.lead_mm} {r.position_hz}/{r.speed_hz}{' DSC' if r.dsc else ''}"

    return table41.mean_absolute_error(rows), tag(bz), tag(bx)


if __name__ == "__main__":
    main()
