"""The parameters of §2 (``Params``, checked once when made) and what a run runs with (``Run``).

``Params`` is the one statement of the section's parameters: their names, defaults,
units and ranges.  ``DEFAULTS`` is its defaults as the notebook writes them (lists
for the sequences), and ``validate`` the entry point of the notebook and of
``compute``.  Making a ``Params`` runs only Python (no compiled code, no file written),
so a bad parameter stops a run before anything is computed or cached.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from ... import fastmap
from ..._validate import check_int, check_names, check_real, check_seed, with_defaults
from ...body import body_from_params
from ...maps.grid import GRIDS as TABLE_GRIDS
from ...maps.grid import MEASURED, sea_starts, spin_range
from ...run import paths

__all__ = ["Params", "Run", "DEFAULTS", "OTHER_MAPS", "GRIDS", "validate"]

#: The fast maps ``map_kinds`` may name (the main ensemble walks the B-spline table).
OTHER_MAPS = ("symplectic", "published", "halforbit")
#: The grids ``refinement_grids`` may name: the authors' nodes, then ours from coarse to
#: fine (``grids.grid_tables``).
GRIDS = ("published", "coarse", "table", "fine")

#: The least value of every integer parameter (orbit counts, trials, sizes).
_LEAST = {"n_trials": 1, "max_orbits": 1, "quiet_orbits": 1, "keep": 4, "group_size": 1,
          "lanes": 1, "confirm_orbits": 4, "continue_orbits": 1, "low_end_runs": 1,
          "low_end_orbits": 1, "fidelity_points": 1, "convergence_trials": 1,
          "convergence_max_orbits": 1, "bootstrap": 1, "n_workers": 0,
          "symplectic_trials": 1, "symplectic_max_orbits": 1, "published_trials": 1,
          "published_max_orbits": 1, "halforbit_trials": 1,
          "halforbit_max_orbits": 1, "arbiter_captures": 1, "arbiter_ode_orbits": 1,
          "arbiter_gali_orbits": 1, "arbiter_map_orbits": 1, "entry_gali_orbits": 1,
          "ode_walks": 0, "ode_walks_orbits": 1, "ode_walks_stage": 1, "stickiness_trials": 1,
          "stickiness_orbits": 1, "refinement_trials": 1, "refinement_max_orbits": 1}


@dataclass(frozen=True)
class Params:
    """The paper's parameters of §2 (the ``parameters`` cell of ``notebooks/captures.py``).

    Orbit counts and sizes are ints, spins floats in units of n; sequences are tuples.
    ``omega0_range``, ``fidelity_range`` and ``low_end_max_n`` may be ``"auto"``:
    derived from the body when the section runs (``resolved``).
    Making one checks and normalises every field (``ValueError`` naming the parameter
    and its range); ``validate`` makes one from a dict of some of them.
    """

    mode: str = "paper"
    n_trials: int = 512                   # random-walk trials
    max_orbits: int = 250_000_000         # orbits per trial at most
    name: str = "2006 HY51"               # the body: its name ...
    e: float = 0.9684                     # ... orbital eccentricity
    period_days: float = 1523.0925        # ... orbital period (days): 4.17 yr
    sigma: float = 0.2                    # ... triaxiality (B - A)/C
    a_au: float = 2.59                    # ... semi-major axis (au; no result depends on it)
    master_seed: int = 2006               # per-trial seeds: ensemble.trial_rng(master_seed, i)
    omega0_range: tuple = (0.0, 970.0)    # initial aphelion spin, uniform (units of n)
    band_n: float = 2.0                   # capture detector: half-width of the band (n)
    rate_rad_per_day: float = 1e-4        # ... largest move of its centre per orbit (rad/d)
    quiet_orbits: int = 200_000           # ... orbits inside the band that make a capture
    keep: int = 2000                      # last map states kept per trial for the classifier
    group_size: int = 32                  # trials per task (checkpointed as they finish)
    lanes: int = 8                        # walks interleaved per core
    confirm_orbits: int = 200             # direct-integration orbits confirming each end state
    confirm_margin_n: float = 0.05        # ... allowed beyond the map's ω range (n), or 50 % of it
    continue_orbits: int = 10_000_000     # map orbits after capture: does the state escape?
    low_end_max_n: float = 100.0          # a captured state below this spin is a low-end stall (n)
    low_end_runs: int = 4                 # direct integrations of the slow end (§3b) ...
    low_end_orbits: int = 20_000          # ... of this many orbits each
    classify_theta_concentration: float = 0.5  # classifier: least R of θ_ap mod π
    fidelity_points: int = 500            # random off-grid points (and as many again above 800 n)
    fidelity_range: tuple = (15.0, 1090.0)  # the walked range of the fidelity test (n)
    convergence_trials: int = 128         # trials per coarser grid of the convergence study
    convergence_max_orbits: int = 50_000_000  # orbits per trial there
    # coarser grids: ((k_omega per band), (k_phi per band)), subsampled from the table
    convergence_levels: tuple = (((2, 2, 2, 2), (1, 1, 1, 1)),
                                 ((1, 1, 1, 1), (2, 2, 2, 2)),
                                 ((2, 2, 2, 2), (2, 2, 2, 2)),
                                 ((2, 4, 4, 4), (2, 2, 2, 2)))
    bootstrap: int = 2000                 # resamples for the 95 % intervals
    map_kinds: tuple = ("symplectic", "published", "halforbit")  # other maps, the same protocol
    symplectic_trials: int = 512          # ... trials on the area-preserving map
    symplectic_max_orbits: int = 250_000_000  # ... orbits per trial there
    published_trials: int = 512           # ... trials on the authors' published map
    published_max_orbits: int = 250_000_000   # ... orbits per trial there
    halforbit_trials: int = 512           # ... trials on the half-orbit map (area-preserving at every spin)
    halforbit_max_orbits: int = 250_000_000   # ... orbits per trial there
    arbiter_captures: int = 48            # ODE arbiter: captures examined per map, half of them
    arbiter_split_n: float = 200.0        # ... above this spin (n), half below (first in trial order)
    arbiter_ode_orbits: int = 10_000      # ... orbits forward and backward from each
    arbiter_gali_orbits: int = 10_000     # ... orbits of GALI(2) from each
    arbiter_map_orbits: int = 1_000_000   # ... orbits of the map control (state moved by 1e-10 n)
    entry_gali_orbits: int = 2000         # entry test: GALI(2) orbits of its bisection (short)
    ode_walks: int = 32                   # the ODE walked with no map from the first starts ...
    ode_walks_orbits: int = 625_000       # ... this many orbits each (and every map alike)
    ode_walks_stage: int = 31_250         # ... checkpointed every this many orbits
    stickiness_trials: int = 128          # stickiness (area-preserving map): its first walks again,
    stickiness_orbits: int = 50_000_000   # ... this long, the detector never stopping them
    stickiness_quiets: tuple = (20_000, 200_000, 2_000_000)  # ... thresholds compared (orbits)
    stickiness_fit_range: tuple = (100.0, 10_000_000.0)  # ... run lengths of the power law
    refinement_grids: tuple = ("published", "coarse", "table", "fine")  # refinement sequence
    refinement_trials: int = 128          # ... trials per grid and map (B-spline, area-preserving)
    refinement_max_orbits: int = 50_000_000   # ... orbits at which its statistics are read
    n_workers: int = 0                    # 0: all cores

    def __post_init__(self):
        def put(name, value):
            object.__setattr__(self, name, value)

        put("mode", paths.check_mode(self.mode))
        for name, lo in _LEAST.items():
            put(name, check_int(name, getattr(self, name), lo))
        put("master_seed", check_seed(self.master_seed, "master_seed"))
        b = body_from_params({k: getattr(self, k) for k in ("name", "e", "period_days",
                                                             "sigma", "a_au")})
        put("e", b.e)
        put("period_days", b.period)
        put("sigma", b.sigma)
        put("a_au", b.a)
        put("band_n", check_real("band_n", self.band_n, 0.0, lo_open=True))
        put("arbiter_split_n", check_real("arbiter_split_n", self.arbiter_split_n, -1e5, 1e5))
        for name in ("rate_rad_per_day", "confirm_margin_n", "low_end_max_n"):
            if not (name == "low_end_max_n" and self.low_end_max_n == "auto"):
                put(name, check_real(name, getattr(self, name), 0.0))
        put("classify_theta_concentration", check_real(
            "classify_theta_concentration", self.classify_theta_concentration, 0.0, 1.0))
        # on the body the mode grids were measured on, the ranges lie inside its grid;
        # another body's grid is derived from it (maps.grid.grid_for), which takes
        # integrations: its ranges are checked against its table when walked, and "auto"
        # derives them from the body (``resolved``)
        grid = TABLE_GRIDS[self.mode]
        lim = ((grid.omega_min, grid.omega_max) if b.key() == MEASURED["body"]
               else (-1e5, 1e5))
        for name in ("omega0_range", "fidelity_range"):
            if getattr(self, name) != "auto":
                put(name, _check_range(name, getattr(self, name), *lim))
        put("convergence_levels", _check_levels(self.convergence_levels))
        put("map_kinds", tuple(check_names("map_kinds", self.map_kinds, OTHER_MAPS)))
        sq = self.stickiness_quiets
        if not isinstance(sq, (list, tuple)) or not sq:
            raise ValueError(f"stickiness_quiets must be a non-empty list of orbit counts >= 1, "
                             f"got {sq!r}")
        put("stickiness_quiets", tuple(check_int("stickiness_quiets", x, 1) for x in sq))
        put("stickiness_fit_range", _check_range("stickiness_fit_range",
                                                 self.stickiness_fit_range, 1.0))
        put("refinement_grids", tuple(check_names("refinement_grids", self.refinement_grids,
                                                  GRIDS)))

    def body(self):
        """The body of these parameters (``body.Body``)."""
        return body_from_params(dataclasses.asdict(self))

    def resolved(self) -> "Params":
        """These parameters with every ``"auto"`` range derived from the body's one-orbit
        scan (``maps.grid.spin_range``; integrations): ``omega0_range`` the sea's
        starts (``maps.grid.sea_starts``), ``fidelity_range`` the sea, [sea_min,
        sea_max], ``low_end_max_n`` 0.0923 of the sea's top (2006 HY51's 100 n of its
        1083.7 n; units of n)."""
        changes = {}
        if self.low_end_max_n == "auto":
            changes["low_end_max_n"] = round(0.0923 * spin_range(self.body()).sea_max, 1)
        if self.omega0_range == "auto":
            changes["omega0_range"] = tuple(sea_starts(self.body()))
        if self.fidelity_range == "auto":
            r = spin_range(self.body())
            changes["fidelity_range"] = (r.sea_min, r.sea_max)
        return dataclasses.replace(self, **changes) if changes else self

    def detector(self) -> fastmap.CaptureDetector:
        """The capture detector of these parameters (band, rate, quiet orbits)."""
        return fastmap.CaptureDetector(band_n=self.band_n, rate_rad_per_day=self.rate_rad_per_day,
                                       quiet_orbits=self.quiet_orbits)

    def trials(self, kind):
        """(trials, orbits per trial) of the ensemble of the map ``kind`` (``"bspline"``:
        the main one, or one of ``OTHER_MAPS``)."""
        if kind == "bspline":
            return self.n_trials, self.max_orbits
        return getattr(self, f"{kind}_trials"), getattr(self, f"{kind}_max_orbits")


@dataclass(frozen=True)
class Run:
    """Where and how the stages run; nothing in it changes a result.

    Attributes
    ----------
    cache : path or None
        The folder of the memos (``run.store.memo``) and of the checkpoints
        (``run.paths.checkpoint_folder``); None: nothing cached (the arbiter and
        stickiness called alone).
    n_workers : int or None
        Threads of the default pool (None: all cores).
    executor : concurrent.futures.Executor, optional
        Passed to every ``run.ensemble.run_tasks``, ``fastmap.run_ensemble`` and
        ``fastmap.run_quiet_ensemble`` (e.g. Dask's ``Client.get_executor()``); None: a
        thread pool of ``n_workers`` threads.
    """

    cache: object = None
    n_workers: int | None = None
    executor: object = None


def _plain(value):
    """Tuples as lists, nested (the notebook's and ci.yaml's spelling of a value)."""
    return [_plain(v) for v in value] if isinstance(value, tuple) else value


#: The defaults, as the notebook's ``parameters`` cell writes them.
DEFAULTS = {f.name: _plain(f.default) for f in dataclasses.fields(Params)}


def validate(params) -> Params:
    """The checked parameters of the section.

    Parameters
    ----------
    params : dict or Params
        Some of the parameters (see ``Params`` for names, units and ranges); missing
        ones take their ``DEFAULTS``.  A ``Params`` is returned as it is (it was checked
        when made).

    Returns
    -------
    Params
        Ints as ints, floats as floats, sequences as tuples.

    Raises
    ------
    ValueError
        Naming the parameter and its allowed range; an unknown name lists the accepted
        ones.
    """
    if isinstance(params, Params):
        return params
    if not isinstance(params, dict):
        raise ValueError(f"params must be a dict, got {type(params).__name__}")
    return Params(**with_defaults(params, DEFAULTS))


def _check_range(name, value, lo=-math.inf, hi=math.inf):
    """(a, b) with lo <= a < b <= hi (floats), else ``ValueError`` naming ``name``."""
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise ValueError(f"{name} must be a pair [a, b] with {lo:g} <= a < b <= {hi:g} "
                         f"(units of n), got {value!r}")
    a = check_real(f"{name}[0]", value[0], lo, hi)
    b = check_real(f"{name}[1]", value[1], lo, hi)
    if not a < b:
        raise ValueError(f"{name} must be a pair [a, b] with a < b (units of n), got {value!r}")
    return (a, b)


def _check_levels(value):
    """Convergence levels: a sequence of (k_omega, k_phi), each a sequence of ints >= 1 (one
    per band of the table); whether they fit the table is checked by ``Table.subsample``."""
    msg = ("convergence_levels must be a list of [k_omega, k_phi] pairs, each a list of "
           "integers >= 1 (one per band), got ")
    if not isinstance(value, (list, tuple)):
        raise ValueError(msg + repr(value))
    out = []
    for lev in value:
        if not isinstance(lev, (list, tuple)) or len(lev) != 2:
            raise ValueError(msg + repr(value))
        pair = []
        for ks in lev:
            if not isinstance(ks, (list, tuple)) or not ks:
                raise ValueError(msg + repr(value))
            pair.append(tuple(check_int("convergence_levels factor", k, 1) for k in ks))
        if len(pair[0]) != len(pair[1]):
            raise ValueError(msg + repr(value))
        out.append(tuple(pair))
    return tuple(out)
