"""What no accepted effect explains, said in one sentence each ("... near N Hz ...").

FRF data: every feature of the final model's signature (:mod:`.signatures`) whose
excess chi^2 is beyond noise and whose RMS error exceeds ``unexplained_db`` -- a
resonance the model lacks or misplaces, with where it is seen and how it behaves with
the slide position, or a dead time -- and, for what the sparse fit does not resolve as a
mode, 1/3-octave bands of an FRF pair whose RMS residual exceeds ``unexplained_sigma``
sigmas and ``unexplained_db`` dB. Peaks and mode rows: measured peaks without a model
partner or more than ``peak_tolerance_pct`` away, grouped by axis and frequency, with
where they are seen against every spectrum of the same point and direction ("at the tool
in y in 8 of 8 spectra, ..., at the tool in z in 0 of 9") and the positions where they
are seen only in a direction no effect of the model acts along (the likelihood's
direction rule, :mod:`slides.compare.modes`: a unit acting along the axis cannot explain
them there). Each names the last round's candidate that reduces it most, if one does by
``reduces``.
"""

from __future__ import annotations

import math

import numpy as np

from slides.compare import modes
from slides.compare.dataset import Dataset
from slides.compare.diagnose import signatures as sg
from slides.compare.diagnose.results import DiagnoseOptions, Unexplained
from slides.compare.metrics import octave_bands
from slides.compare.residuals import NEPER_DB, Evaluation


def _band_db(data: Dataset, ev: Evaluation, feature: sg.Feature) -> tuple[float, int]:
    """Weighted RMS error [dB] and points of ``ev`` in ``feature``'s band at each position."""
    e2, w, n = 0.0, 0.0, 0
    for i, item in enumerate(data.frfs):
        f = item.frequency
        if feature.kind == "mode":
            axis, x, z = item.setting
            fp = feature.frequencies.get(x if axis == "x" else z, feature.frequency)
            half = max(3 * feature.damping, 0.08)
            sel = (f >= fp * (1 - half)) & (f < fp * (1 + half))
        else:
            sel = np.full(f.size, item.frf.id in feature.frfs)
        e2 += float(np.sum(item.weight[sel] * np.abs(ev.frf_error[i][sel]) ** 2))
        w += float(np.sum(item.weight[sel]))
        n += int(sel.sum())
    return (NEPER_DB * math.sqrt(e2 / w) if w > 0 else 0.0), n


def _reducer(last_round, share_of, opts: DiagnoseOptions) -> str | None:
    """The last round's candidate that removes the largest share (at least ``reduces``).

    ``last_round``: its :class:`~.results.Candidate` rows (a :class:`~.results.Round`),
    each judged by its fit's evaluation.
    """
    best, best_share = None, 0.0
    for cand in last_round:
        ev = None if cand.fit is None else cand.fit.evaluation
        if ev is None or ev.failed or getattr(cand, "not_this", ""):
            continue  # (a unit whose values are not its effect's physics reduces nothing)
        share = share_of(ev)
        if share > best_share:
            best, best_share = cand.label, share
    return best if best_share >= opts.reduces else None


def features_left(
    data: Dataset,
    final: Evaluation,
    signature: sg.Signature,
    last_round,
    opts: DiagnoseOptions,
    design: Evaluation | None = None,
) -> list[Unexplained]:
    """The final signature's features beyond noise (module docstring); those the design's
    nominal values refitted (``design``) halve are a design value off, not listed."""
    out = []
    for feat in signature.features:
        exc = sg.feature_excess(feat, data, final)
        total = sum(v for v in exc.values() if math.isfinite(v))
        db, n = _band_db(data, final, feat)
        if n == 0 or not sg.significant(total, n) or db < opts.unexplained_db:
            continue
        if feat.kind == "mode" and feat.damping >= 0.3 and feat.seen < 2:
            continue  # a broad, one-position shape: reported by the bands below if real

        def share(ev, feat=feat, total=total):
            after = sum(sg.feature_excess(feat, data, ev).values())
            return 1.0 - after / total if total > 0 else 0.0

        if design is not None and not design.failed and share(design) >= 0.5:
            continue
        reduced = _reducer(last_round, share, opts)
        tail = (
            "no library effect reduces it"
            if reduced is None
            else f"{reduced} reduces it but is not supported by the data as a whole"
        )
        where = ", ".join(f"{k} {100 * v:.0f} %" for k, v in feat.where.items() if v > 0.05)
        if feat.kind == "delay":
            text = f"unexplained {feat.describe()} up to {feat.frequency:.0f} Hz; {tail}"
            kind = "delay"
        else:
            text = f"unexplained {feat.describe()}; {db:.1f} dB RMS there; {tail}"
            kind = "resonance"
        out.append(Unexplained(kind, feat.frequency, feat.band, where, db, reduced, text))
    return out


def bands_left(
    data: Dataset,
    final: Evaluation,
    last_round,
    opts: DiagnoseOptions,
    covered=(),
    design: Evaluation | None = None,
) -> list[Unexplained]:
    """1/3-octave bands of an FRF pair beyond ``unexplained_sigma`` and ``unexplained_db``
    that no feature in ``covered`` (``(lo, hi)`` bands) already names."""
    out: list[Unexplained] = []
    if not data.frfs:
        return out
    chi = [
        (np.abs(e) / item.sigma) ** 2 for e, item in zip(final.frf_error, data.frfs, strict=True)
    ]
    f_all = np.concatenate([i.frequency for i in data.frfs])
    bands = octave_bands(f_all.min(), f_all.max(), 3)
    pairs: dict[str, list[int]] = {}
    for i, item in enumerate(data.frfs):
        pairs.setdefault(f"{item.frf.input} -> {item.frf.output}", []).append(i)
    for pair, idx in pairs.items():
        flagged = []
        for band in bands:
            c, n, e2, w = 0.0, 0, 0.0, 0.0
            for i in idx:
                item = data.frfs[i]
                sel = (item.frequency >= band.lo) & (item.frequency < band.hi)
                c += float(np.sum(chi[i][sel]))
                n += int(sel.sum())
                e2 += float(np.sum(item.weight[sel] * np.abs(final.frf_error[i][sel]) ** 2))
                w += float(np.sum(item.weight[sel]))
            if n == 0:
                continue
            rms_sigma = math.sqrt(c / n)
            db = NEPER_DB * math.sqrt(e2 / w) if w > 0 else 0.0
            if rms_sigma > opts.unexplained_sigma and db > opts.unexplained_db:
                flagged.append((band, c, db))
        groups: list[list] = []
        for g in flagged:
            if groups and abs(groups[-1][-1][0].hi - g[0].lo) < 1e-6 * g[0].lo:
                groups[-1].append(g)
            else:
                groups.append([g])
        for grp in groups:
            lo, hi = grp[0][0].lo, grp[-1][0].hi
            # what a reported feature already names is left out: the rest of the band
            # must still be beyond noise (a wide band around a named mode is not a second
            # finding; a missing light mode's ln-error reaches a 1/3 octave beyond the
            # mode's own band, hence the factor 1.25)
            fs, es, c, n, e2, w = [], [], 0.0, 0, 0.0, 0.0
            for i in idx:
                item = data.frfs[i]
                f = item.frequency
                sel = (f >= lo) & (f < hi)
                for a, b in covered:
                    sel &= ~((f >= a / 1.25) & (f < b * 1.25))
                fs.append(f[sel])
                es.append(np.abs(final.frf_error[i][sel]))
                c += float(np.sum(chi[i][sel]))
                n += int(sel.sum())
                e2 += float(np.sum(item.weight[sel] * np.abs(final.frf_error[i][sel]) ** 2))
                w += float(np.sum(item.weight[sel]))
            if n == 0 or not (
                math.sqrt(c / n) > opts.unexplained_sigma
                and w > 0
                and NEPER_DB * math.sqrt(e2 / w) > opts.unexplained_db
            ):
                continue
            fcat, ecat = np.concatenate(fs), np.concatenate(es)
            f0 = float(fcat[int(np.argmax(ecat))])
            db = max(g[2] for g in grp)
            chi_here = sum(g[1] for g in grp)

            def share(ev, idx=idx, lo=lo, hi=hi, chi_here=chi_here):
                after = 0.0
                for i in idx:
                    item = data.frfs[i]
                    sel = (item.frequency >= lo) & (item.frequency < hi)
                    after += float(np.sum((np.abs(ev.frf_error[i][sel]) / item.sigma[sel]) ** 2))
                return 1.0 - after / chi_here if chi_here > 0 else 0.0

            if design is not None and not design.failed and share(design) >= 0.5:
                continue  # a design value off (suspect fields)
            reduced = _reducer(last_round, share, opts)
            ids = [data.frfs[i].frf.id for i in idx]
            tail = (
                "no library effect reduces it"
                if reduced is None
                else f"{reduced} reduces it but is not supported by the data as a whole"
            )
            text = (
                f"unexplained residual near {f0:.0f} Hz in the {pair} FRF "
                f"({len(ids)} measurement{'s' if len(ids) > 1 else ''}, up to {db:.1f} dB "
                f"RMS in {lo:.0f}-{hi:.0f} Hz); {tail}"
            )
            out.append(
                Unexplained("frf", f0, (lo, hi), f"{pair} ({', '.join(ids)})", db, reduced, text)
            )
    return out


def peaks_left(
    data: Dataset,
    final: Evaluation,
    last_round,
    opts: DiagnoseOptions,
    design: Evaluation | None = None,
) -> list[Unexplained]:
    """Measured peaks and mode rows without a model partner within ``peak_tolerance_pct``
    (those the design's values refitted halve: a design value off, not listed)."""
    out: list[Unexplained] = []
    items = [*data.peaks, *data.modes]
    if not items or final.failed:
        return out
    pa = final.peak_residuals() ** 2
    bad = []
    for i, (m, item) in enumerate(zip(final.matches, items, strict=True)):
        err = None if not m.partner else abs(m.error_pct)
        if err is None or err > opts.peak_tolerance_pct:
            bad.append((i, item, m, err))
    bad.sort(key=lambda t: (t[1].axis, t[1].frequency))
    clusters: list[list] = []
    for b in bad:
        if (
            clusters
            and clusters[-1][0][1].axis == b[1].axis
            and b[1].frequency <= clusters[-1][0][1].frequency * 1.08
        ):
            clusters[-1].append(b)
        else:
            clusters.append([b])
    for cl in clusters:
        f = [b[1].frequency for b in cl]
        axis = cl[0][1].axis
        srcs = sorted({b[1].source.split(":")[-1] for b in cl})
        idx = [b[0] for b in cl]
        chi_here = float(np.sum(pa[idx]))

        def share(ev, idx=idx, chi_here=chi_here):
            after = float(np.sum(ev.peak_residuals()[idx] ** 2))
            return 1.0 - after / chi_here if chi_here > 0 else 0.0

        if design is not None and not design.failed and share(design) >= 0.5:
            continue
        reduced = _reducer(last_round, share, opts)
        unpaired = sum(b[3] is None for b in cl)
        f0 = float(np.median(f))
        errs = [b[3] for b in cl if b[3] is not None]
        what = (
            f"no model mode within {100 * (modes.PARTNER_RANGE - 1):.0f} %"
            if unpaired == len(cl)
            else f"model modes {min(errs):.1f}-{max(errs):.1f} % away"
            if not unpaired
            else f"{unpaired} without a model mode, others up to {max(errs):.1f} % away"
        )
        tail = (
            "no library effect reduces it"
            if reduced is None
            else f"{reduced} reduces it but is not supported by the data as a whole"
        )
        more = " ..." if len(srcs) > 6 else ""
        where = (
            f"axis {axis}: {len(cl)} peak{'s' if len(cl) > 1 else ''} ({', '.join(srcs[:6])}{more})"
        )
        seen = _seen_where(data, [b[1] for b in cl], axis)
        why = _off_axis(cl, axis)
        text = (
            f"unexplained peak{'s' if len(cl) > 1 else ''} near {f0:.0f} Hz on the {axis} axis "
            f"({min(f):.0f}-{max(f):.0f} Hz, {len(cl)} measured, {what}; {seen}{why}); {tail}"
        )
        cap = 100 * math.log(modes.PARTNER_RANGE)
        err = float(np.sqrt(np.mean([(e if e is not None else cap) ** 2 for *_, e in cl])))
        out.append(Unexplained("peak", f0, (min(f), max(f)), where, err, reduced, text))
    return out


def _own_position(item) -> float:
    axis, x, z = item.setting
    return x if axis == "x" else z


def _off_axis(cluster, axis: str) -> str:
    """The cluster's peaks seen, at their slide position, only in a direction no effect of
    the model acts along (:attr:`~slides.compare.modes.ModeMatch.reason`), as a clause."""
    acting = {_own_position(b[1]) for b in cluster if not b[2].reason}
    alone = [b[1] for b in cluster if b[2].reason and _own_position(b[1]) not in acting]
    if not alone:
        return ""
    where = sorted({f"the {p.point_kind} in {p.direction}" for p in alone})
    labels = sorted({p.position_label or f"{_own_position(p) * 1e3:g} mm" for p in alone})
    return (
        f"; at position{'s' if len(labels) > 1 else ''} {', '.join(labels)} only at "
        f"{' and '.join(where)}, a direction no effect of the model acts along: a unit acting "
        f"along {axis} cannot explain {'them' if len(alone) > 1 else 'it'} there"
    )


def _seen_where(data: Dataset, items, axis: str) -> str:
    """Where peaks ``items`` were seen, against every spectrum of the same point and
    direction on ``axis`` ("seen at the tool in y in 8 of 8 spectra, ..., at the tool in
    z in 0 of 9"): the per-point evidence of a peak cluster."""
    spectra: dict[tuple, set] = {}
    for p in data.peaks:
        if p.axis == axis:
            spectra.setdefault((p.point_kind, p.direction), set()).add(p.source)
    hit: dict[tuple, set] = {}
    for p in items:
        if hasattr(p, "point_kind"):
            hit.setdefault((p.point_kind, p.direction), set()).add(p.source)
    parts = [
        f"at the {k[0]} in {k[1]} in {len(hit.get(k, ()))} of {len(v)} spectra"
        for k, v in sorted(spectra.items(), key=lambda kv: (-len(hit.get(kv[0], ())), kv[0]))
    ]
    return "seen " + ", ".join(parts) if parts else ""


def unexplained(
    data: Dataset,
    final: Evaluation,
    signature: sg.Signature | None,
    last_round,
    opts: DiagnoseOptions,
    design: Evaluation | None = None,
) -> tuple[Unexplained, ...]:
    """Everything left (module docstring), strongest features first, then bands and peaks."""
    if final.failed:
        return ()
    out = []
    if signature is not None:
        out += features_left(data, final, signature, last_round, opts, design)
    covered = [u.band for u in out]
    out += bands_left(data, final, last_round, opts, covered, design)
    out += peaks_left(data, final, last_round, opts, design)
    return tuple(out)
