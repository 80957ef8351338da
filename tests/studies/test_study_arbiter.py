"""hy51lib.studies.captures.arbiter: the time-reversal symmetry it relies on, the decay law of
GALI(2), the exact binomial intervals, and the verdicts on known regular and chaotic
states of 2006 HY51."""
import numpy as np
import pytest

from hy51lib import HY51, planar
from hy51lib.studies.captures import Run, arbiter


@pytest.mark.parametrize("th0, w0, n, tol", [(0.1, 964.0, 30, 1e-8),   # in the island
                                              (0.7, 40.3, 2, 1e-5)])    # chaotic sea
def test_reverse_is_the_orbit_backward(th0, w0, n, tol):
    """Forward n orbits, then backward n orbits from there: back through the same
    aphelion states (to the integrator's error, amplified by chaos in the sea)."""
    th, om = planar.aphelion_section(th0, w0, n, HY51)
    tb, ob = arbiter.reverse(th[-1], om[-1], n, HY51)
    np.testing.assert_allclose(ob[::-1], om, rtol=0, atol=tol)
    np.testing.assert_allclose(tb[::-1], th, rtol=0, atol=tol)


def test_decay_law_on_synthetic_series():
    k = np.arange(2001.0)
    e = arbiter.decay_law(np.exp(-0.02 * k))
    assert e["law"] == "exponential" and e["rate"] == pytest.approx(0.02, rel=1e-6)
    p = arbiter.decay_law(np.concatenate(([1.0], 3.0 / k[1:])))
    assert p["law"] == "power" and p["exponent"] == pytest.approx(1.0, rel=1e-6)
    assert arbiter.decay_law(np.ones(8))["law"] == "undetermined"


def test_clopper_pearson_exact_values():
    # k = 0 of n: the upper end solves (1 - p)^n = 0.025
    assert arbiter.clopper_pearson(0, 10) == [0.0, pytest.approx(1 - 0.025 ** 0.1)]
    lo, hi = arbiter.clopper_pearson(5, 10)
    assert lo == pytest.approx(0.187086, abs=1e-6) and hi == pytest.approx(0.812914, abs=1e-6)
    assert arbiter.clopper_pearson(0, 0) == [0.0, 1.0]


def test_leave_orbit_and_select():
    assert arbiter.leave_orbit([1.0, 2.0, 5.0, 1.0], 0.0, 3.0) == 2
    assert arbiter.leave_orbit([1.0, 2.0], 0.0, 3.0) == -1
    w = {"reason": np.array(["max_orbits", "captured", "captured", "left_table", "captured",
                             "captured", "captured"]),
         "omega": np.array([5.0, 900.0, 950.0, 3.0, 12.0, 800.0, 30.0])}
    # as many high-spin as low-spin captures, the first of each in trial order
    assert list(arbiter.select(w, 2)) == [1, 4]
    assert list(arbiter.select(w, 4)) == [1, 2, 4, 6]
    # a side with fewer captures gives what it has, the other is not filled up
    assert list(arbiter.select(w, 8)) == [1, 2, 4, 5, 6]
    assert list(arbiter.select(w, 4, split_n=925.0)) == [1, 2, 4]
    assert list(arbiter.select(w, 2, split_n=1e4)) == [1]


def test_verdicts_on_known_states():
    """The centre of the 964:1 island (Fig. 3) is regular and stays in its band both
    ways; a state of the chaotic sea at 300 n is chaotic and leaves."""
    reg = arbiter.gali_task((0.0, 964.0, 300, 1e-10, HY51))
    assert not reg["gali_reached"] and reg["law"] == "power"
    reg = arbiter.band_task((0.0, 964.0, 962.0, 966.0, 300, HY51, True, True))
    assert reg["leave_forward"] == reg["leave_backward"] == -1
    assert reg["omega_forward"].size == 301
    cha = arbiter.gali_task((0.3, 300.0, 300, 1e-10, HY51))
    assert cha["gali_reached"] and cha["gali_count"] < 300
    cha = arbiter.band_task((0.3, 300.0, 298.0, 302.0, 300, HY51, True, False))
    assert cha["leave_forward"] >= 0 and cha["leave_backward"] >= 0
    assert "omega_forward" not in cha
    # forward only: the same forward verdict, no backward run
    fwd = arbiter.band_task((0.3, 300.0, 298.0, 302.0, 300, HY51, False, False))
    assert fwd["leave_forward"] == cha["leave_forward"] and "leave_backward" not in fwd
    # the second indicator on the same runs, long enough for NAFF to resolve the main
    # frequency (1000 orbits): the island's centre keeps its frequencies, the sea does not
    reg = arbiter.band_task((0.0, 964.0, 962.0, 966.0, 1000, HY51, False, False))
    assert reg["regular_frequency"] is True and reg["frequency_drift"] < 1e-7
    cha = arbiter.band_task((0.3, 300.0, 298.0, 302.0, 1000, HY51, False, False))
    assert cha["regular_frequency"] is False and cha["rotation_drift"] > 1e-6
    short = arbiter.band_task((0.0, 964.0, 962.0, 966.0, 20, HY51, False, False))
    assert short["regular_frequency"] is None         # too short to split in two halves


def _toy_case(cache):
    """A small table, three walks of which two are captured (both above 200 n:
    ``n_captures`` 4 examines both), and the arbiter's arguments for them (short runs,
    cached in ``cache``)."""
    from hy51lib.maps.bspline import Table
    from hy51lib.maps.grid import Band, GridSpec
    m = Table.from_function(GridSpec((Band(950.0, 980.0, 0.5, 8),)),
                            lambda W, PH: (0.01 * np.sin(2 * PH), 0.0 * W), body=HY51)
    walks = {"reason": np.array(["captured", "max_orbits", "captured"]),
             "theta": np.array([0.0, 0.3, 0.4]), "omega": np.array([964.0, 964.0, 964.1]),
             "theta0": np.array([0.1, 0.2, 0.3]), "omega0": np.array([964.2, 963.0, 964.0]),
             "capture_orbit": np.array([3, -1, 2]),
             "last_omega": np.tile([963.9, 964.0, 964.1], (3, 1))}
    kw = dict(n_captures=4, ode_orbits=15, gali_orbits=15, map_orbits=50,
              run=Run(cache, 1))
    return m, walks, kw


def _stand_in(monkeypatch, name, fn):
    """Put ``fn`` in place of ``arbiter.<name>`` under its name, so that the checkpoints
    of the real task are found for it (they are keyed by the task's name)."""
    real = getattr(arbiter, name)
    fn.__qualname__, fn.__module__ = real.__qualname__, real.__module__
    monkeypatch.setattr(arbiter, name, fn)
    return real


def test_an_interrupted_arbiter_resumes_from_its_checkpoints(tmp_path, monkeypatch):
    """Every examined capture is checkpointed as it finishes: with the memo gone, a
    rerun reads all of them back (the integrations are not called again) and returns
    the same verdicts."""
    m, walks, kw = _toy_case(tmp_path)
    first = arbiter.arbiter(m, walks, HY51, **kw)
    assert first["n"] == 2
    memo = list(tmp_path.glob("arbiter-*"))
    assert memo
    for f in memo:
        f.unlink()                                   # the result is gone, the checkpoints stay
    assert any((tmp_path / "checkpoints").iterdir())

    for name in ("band_task", "gali_task"):
        def recomputed(task):
            raise AssertionError("a checkpointed capture was integrated again")
        _stand_in(monkeypatch, name, recomputed)
    again = arbiter.arbiter(m, walks, HY51, **kw)
    for k in ("gali_count", "leave_forward", "leave_backward", "control_leave", "map_control"):
        assert np.array_equal(first["per_capture"][k], again["per_capture"][k])
    assert {k: v for k, v in first.items() if k != "per_capture"} == \
        {k: v for k, v in again.items() if k != "per_capture"}
    # the resumed run did no ODE work, but reports the whole job's
    assert int(again["per_capture"]["resumed"]) == 6          # band, onset and GALI runs
    assert float(again["per_capture"]["task_seconds"]) == pytest.approx(
        float(first["per_capture"]["task_seconds"]))


def test_a_new_tangent_kernel_reruns_only_gali(tmp_path, monkeypatch):
    """The band runs and GALI(2) are cached apart: with another tangent-kernel version
    the band runs (at least 86 % of the arbiter's work) are read back, only GALI(2) is redone,
    and the verdicts are those of the first run."""
    from hy51lib import gali
    m, walks, kw = _toy_case(tmp_path)
    first = arbiter.arbiter(m, walks, HY51, **kw)
    assert len(list(tmp_path.glob("arbiter-bspline-ode-*.npz"))) == 1
    assert len(list(tmp_path.glob("arbiter-bspline-gali-*.npz"))) == 1
    calls = {"gali": 0}

    def counted(task):
        calls["gali"] += 1
        return real(task)

    def no_band(task):
        raise AssertionError("the band runs were redone for a tangent-kernel change")
    real = _stand_in(monkeypatch, "gali_task", counted)
    _stand_in(monkeypatch, "band_task", no_band)
    version = gali.kernel_version("taylor")
    monkeypatch.setattr(gali, "kernel_version", lambda method="dop853": version + "+next")
    again = arbiter.arbiter(m, walks, HY51, **kw)
    assert calls["gali"] == 2
    assert len(list(tmp_path.glob("arbiter-bspline-gali-*.npz"))) == 2
    for k in ("gali_count", "gali_reached", "leave_forward", "leave_backward", "control_leave"):
        assert np.array_equal(first["per_capture"][k], again["per_capture"][k])
