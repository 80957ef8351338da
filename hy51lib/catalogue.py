"""The atlas catalogue: resonance islands found by a scan, grouped, classified and centred.

``group_islands`` merges adjacent stable scan points of one commensurability into
islands; ``catalogue_islands`` turns a scan (``islands.scan_task`` results) into
catalogue rows (``CATALOGUE_COLUMNS``); ``apply_centre`` refines a row with its
symmetric centre (``islands.symmetric_center``); ``on_catalogue`` tells which states
fall inside a catalogued island (used to cross-check the captures of the fast map).
"""
from __future__ import annotations

import math

import numpy as np

from ._validate import check_finite
from .islands import wrap_pi

__all__ = ["group_islands", "CATALOGUE_COLUMNS", "catalogue_islands", "on_symmetry_line",
           "apply_centre", "on_catalogue"]


def group_islands(omega, keys, stable, step, *, max_gap=1):
    """Group the stable starts of one scan line into islands.

    Parameters
    ----------
    omega : array_like, shape (n,)
        Start spins of the scan line (any order), units of n.
    keys : sequence, shape (n,)
        What must agree within an island (e.g. (label, commensurability)).
    stable : array_like of bool, shape (n,)
    step : float
        Scan step, n.  Starts farther apart than ``max_gap`` steps (plus 1 %)
        are never joined, nor are starts separated by an unstable one.
    max_gap : int
        >= 1.

    Returns
    -------
    list of ndarray
        Indices into ``omega`` of each island's starts, in increasing omega.
    """
    omega = np.asarray(omega, dtype=float)
    stable = np.asarray(stable, dtype=bool)
    keys = list(keys)
    if omega.ndim != 1 or stable.shape != omega.shape or len(keys) != omega.size:
        raise ValueError("omega, keys and stable must have the same length")
    step = check_finite("step", step)
    if not step > 0:
        raise ValueError(f"step must be > 0 n, got {step!r}")
    if int(max_gap) < 1:
        raise ValueError(f"max_gap must be >= 1, got {max_gap!r}")
    order = np.argsort(omega, kind="stable")
    groups, cur = [], []
    limit = step * int(max_gap) * 1.01
    for i in order:
        if not stable[i]:
            if cur:
                groups.append(np.array(cur))
                cur = []
            continue
        if cur and (omega[i] - omega[cur[-1]] <= limit) and keys[i] == keys[cur[-1]]:
            cur.append(i)
        else:
            if cur:
                groups.append(np.array(cur))
            cur = [i]
    if cur:
        groups.append(np.array(cur))
    return groups


CATALOGUE_COLUMNS = ("island", "line_theta_rad", "kind", "orientation", "label",
                     "commensurability", "center_omega_n", "center_theta_rad",
                     "omega_lo_n", "omega_hi_n", "n_starts", "half_width_omega_n",
                     "half_width_theta_rad", "resolution_omega_n", "omega_level_high_n",
                     "omega_level_low_n", "trace", "elliptic", "member_labels")


def catalogue_islands(scan, step):
    """Group the stable starts of a scan into islands (rows of the atlas catalogue).

    Parameters
    ----------
    scan : list of dict
        :func:`scan_start` results (any mix of scan lines).
    step : float
        The scan step in omega, n.

    Returns
    -------
    list of dict
        One row per island (see ``CATALOGUE_COLUMNS``) and ``members``, the indices
        of its starts in ``scan``.

    Notes
    -----
    An island is a run of adjacent stable starts of one line with the same
    commensurability (the classifier may name the starts of one resonance
    differently, e.g. the period-2 islands of a jumping resonance and the regular
    orbits around them); its kind, orientation and label are the most frequent among
    its members (ties: the most central member's), all counted in ``member_labels``.
    Centre: the member of that label whose section keeps closest to its theta cycle
    (smallest ``theta_dev``); its omega is that member's mean aphelion spin (for
    jumping: the level nearest its start).  Half-widths: omega, half the extent of
    the stable starts plus half a step (resolution +- step/2); theta, the largest
    |theta_ap - cycle| of any member (the outermost invariant curve found: a lower
    bound).
    """
    step = check_finite("step", step)
    if not step > 0:
        raise ValueError(f"step must be > 0 n, got {step!r}")
    lines = sorted({round(r["theta0"], 12) for r in scan})
    rows = []
    for lt in lines:
        idx = [i for i, r in enumerate(scan) if round(r["theta0"], 12) == lt]
        om = np.array([scan[i]["omega0"] for i in idx])
        st = np.array([bool(scan[i]["stable"]) for i in idx])
        keys = [scan[i]["commensurability"] for i in idx]
        for g in group_islands(om, keys, st, step):
            members = [idx[j] for j in g]
            rs = [scan[i] for i in members]
            devs = [r["theta_dev"] if r["theta_dev"] is not None else math.inf for r in rs]
            counts = {}
            for r in rs:
                counts[r["label"]] = counts.get(r["label"], 0) + 1
            top = max(counts.values())
            central = rs[int(np.argmin(devs))]
            label = central["label"] if counts[central["label"]] == top else \
                next(lb for lb in counts if counts[lb] == top)
            pick = [k for k, r in enumerate(rs) if r["label"] == label]
            c = rs[min(pick, key=lambda k: devs[k])]
            w_c = c["omega_mean"]
            hi_lvl = lo_lvl = None
            if c["kind"] == "jumping" and c["omega_levels"]:
                hi_lvl, lo_lvl = c["omega_levels"]
                w_c = hi_lvl if abs(hi_lvl - c["omega0"]) < abs(lo_lvl - c["omega0"]) else lo_lvl
            th_c = float(c["theta_cycle"][0]) if c["theta_cycle"] else float(lt)
            w0s = [r["omega0"] for r in rs]
            finite = [d for d in devs if math.isfinite(d)]
            rows.append({
                "island": len(rows), "line_theta_rad": float(lt), "kind": c["kind"],
                "orientation": c["orientation"], "label": c["label"],
                "commensurability": c["commensurability"], "center_omega_n": float(w_c),
                "center_theta_rad": th_c % math.pi,
                "omega_lo_n": float(min(w0s)), "omega_hi_n": float(max(w0s)),
                "n_starts": len(rs),
                "half_width_omega_n": 0.5 * (max(w0s) - min(w0s)) + 0.5 * step,
                "half_width_theta_rad": float(max(finite)) if finite else None,
                "resolution_omega_n": 0.5 * step, "omega_level_high_n": hi_lvl,
                "omega_level_low_n": lo_lvl, "trace": None, "elliptic": None,
                "member_labels": ";".join(f"{k}:{v}" for k, v in
                                          sorted(counts.items(), key=lambda kv: -kv[1])),
                "members": members})
    return rows


def on_symmetry_line(row):
    """Is a catalogue row a regular or jumping island on its own symmetry line?

    Aligned islands on theta_ap = 0, sidewise ones on theta_ap = pi/2 (mod pi): there the
    symmetric periodic point (:func:`symmetric_center`) is the island's centre.
    """
    lt = row["line_theta_rad"] % math.pi
    return row["kind"] in ("regular", "jumping") and (
        (row["orientation"] == "aligned" and min(lt, math.pi - lt) < 1e-9) or
        (row["orientation"] == "sidewise" and abs(lt - math.pi / 2) < 1e-9))


def apply_centre(row, centre, scan, step):
    """Put a symmetric periodic point into a catalogue row (in place); True if used.

    Used when it has the row's commensurability and lies within a step of the row's
    stable starts: the row's centre becomes it, with its ``trace`` and ``elliptic``.
    A row whose centre has period-doubled (trace < -2) and that holds jumping starts
    is the jumping resonance born there: kind "jumping", centre the (unstable)
    periodic point, levels the median of its jumping members' levels.

    Parameters
    ----------
    row : dict
        From :func:`catalogue_islands`.
    centre : dict
        From :func:`symmetric_center` (or ``{"error": ...}``).
    scan : list of dict
        The records the row's ``members`` index.
    step : float
        Scan step, n.
    """
    if "error" in centre or centre.get("commensurability") != row["commensurability"]:
        return False
    if not row["omega_lo_n"] - step <= centre["omega"] <= row["omega_hi_n"] + step:
        return False
    row["center_omega_n"] = float(centre["omega"])
    row["center_theta_rad"] = float(centre["theta_a"]) % math.pi
    row["trace"] = float(centre["trace"])
    row["elliptic"] = bool(abs(centre["trace"]) < 2)
    jumpers = [scan[i] for i in row["members"] if scan[i]["kind"] == "jumping"
               and scan[i]["omega_levels"]]
    if centre["trace"] < -2 and jumpers:
        row["kind"] = "jumping"
        row["label"] = f"jumping {row['orientation']}"
        row["omega_level_high_n"] = float(np.median([r["omega_levels"][0] for r in jumpers]))
        row["omega_level_low_n"] = float(np.median([r["omega_levels"][1] for r in jumpers]))
    elif row["kind"] == "jumping":
        row["omega_level_high_n"] = row["omega_level_low_n"] = None
        row["kind"], row["label"] = "regular", f"regular {row['orientation']}"
    return True


def on_catalogue(theta, omega, rows, *, scale=1.0):
    """For each aphelion state, is it inside a catalogued island?

    Inside: (wrap(theta - theta_c)/hw_theta)^2 + ((omega - omega_c)/hw_omega)^2 <= scale^2
    for some row (hw_theta at least 0.02 rad so a point-like island still counts).

    Returns
    -------
    ndarray of bool, and ndarray of int (the island index, -1 if none)
    """
    theta = np.atleast_1d(np.asarray(theta, dtype=float))
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    if theta.shape != omega.shape:
        raise ValueError("theta and omega must have the same shape")
    which = np.full(theta.shape, -1, dtype=int)
    for r in rows:
        hw_t = max(r["half_width_theta_rad"] or 0.0, 0.02)
        hw_w = r["half_width_omega_n"]
        d = (wrap_pi(theta - r["center_theta_rad"]) / hw_t) ** 2 + \
            ((omega - r["center_omega_n"]) / hw_w) ** 2
        which[(d <= scale ** 2) & (which < 0)] = r["island"]
    return which >= 0, which
