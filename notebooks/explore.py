# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Explorer: any start, any body
#
# Pick the triaxiality σ = (B − A)/C, the eccentricity e and a start at aphelion
# (θ0, ω0); see its aphelion section by direct integration of the planar equation, the
# fast map's from the same start beside it, and what the classifier makes of it.
#
# **Run it live**: `pip install -e ".[live]"`, then `jupyter lab notebooks/explore.py`
# (jupytext opens it as a notebook).  With `%matplotlib widget` (the `ipympl` package)
# a click on the section plot starts a new orbit there; the sliders set σ, e, θ0, ω0 and
# the number of orbits.  The fast map is shown only where a table of that body is
# already cached (`make figures` builds the one of 2006 HY51; another body's takes
# minutes: `hy51lib.maps.load("bspline", body)`).  Below, a rendered example: the
# centre of the 964:1 island.

# %% tags=["parameters"]
mode = "paper"
name = "2006 HY51"             # the body: its name ...
e = 0.9684                     # ... orbital eccentricity
period_days = 1523.0925        # ... orbital period (days): 4.17 yr
sigma = 0.2                    # ... triaxiality (B - A)/C
a_au = 2.59                    # ... semi-major axis (au; labels only)
theta0 = 3.141592653589793
omega0 = 964.0
n_orbits = 60

# %%
import math

import matplotlib.pyplot as plt

from hy51lib.run import outputs
from hy51lib.studies import explore

params = explore.validate(dict(mode=mode, name=name, e=e, period_days=period_days,
                               sigma=sigma, a_au=a_au, theta0=theta0, omega0=omega0,
                               n_orbits=n_orbits))


# %%
def draw(ax, res, params):
    """The direct section (blue) and the fast map's (orange crosses) in the θ_ap–ω_ap plane."""
    ax.clear()
    ax.plot(res["theta_ap"], res["omega_ap"], "o", ms=3, color="C0",
            label="direct integration")
    if res["map_theta_ap"] is not None:
        ax.plot(res["map_theta_ap"], res["map_omega_ap"], "x", ms=4, color="C1",
                label="fast map")
    ax.plot([params["theta0"] % math.pi], [params["omega0"]], "*", ms=12, color="k",
            label="start")
    ax.set_xlabel(r"$\theta_{\rm ap}$ mod $\pi$ (rad)")
    ax.set_ylabel(r"$\omega_{\rm ap}$ ($n$)")
    ax.ticklabel_format(useOffset=False)
    ax.set_title(rf"$\sigma$ = {params['sigma']:g}, $e$ = {params['e']:g}: {res['label']}"
                 + (f" {res['commensurability']}" if res["commensurability"] else ""))
    ax.legend(loc="best", fontsize=8)


res = explore.compute(params)
fig, ax = plt.subplots(figsize=(6, 4))
draw(ax, res, params)
outputs.savefig(fig, "explore", "example", mode, body=params)
outputs.save_results("explore", mode, {k: res[k] for k in ("body", "label", "kind",
                                                           "commensurability", "omega_mean_n",
                                                           "omega_spread_n", "map_note")},
                     parameters=params)
print(f"{params['n_orbits']} orbits from theta0 = {params['theta0']:.4f} rad, "
      f"omega0 = {params['omega0']:.4f} n: {res['label']} {res['commensurability'] or ''}; "
      f"spread of omega_ap {res['omega_spread_n']:.2e} n; {res['map_note']}")

# %% [markdown]
# ## The widgets
# Executed here without a live kernel they only render their controls; in Jupyter they
# recompute on every change (about 2 ms per orbit of direct integration).

# %%
import ipywidgets as w

sliders = {"sigma": w.FloatSlider(value=params["sigma"], min=0.01, max=0.6, step=0.01,
                                  description="σ"),
           "e": w.FloatSlider(value=params["e"], min=0.5, max=0.99, step=0.0001,
                              readout_format=".4f", description="e"),
           "theta0": w.FloatSlider(value=params["theta0"], min=0.0, max=math.pi,
                                   step=0.01, description="θ0 (rad)"),
           "omega0": w.FloatText(value=params["omega0"], description="ω0 (n)"),
           "n_orbits": w.IntSlider(value=params["n_orbits"], min=5, max=500,
                                   description="orbits")}
verdict = w.Label()


def update(**kw):
    p = explore.validate({**params, **kw})
    r = explore.compute(p)
    draw(ax, r, p)
    fig.canvas.draw_idle()
    verdict.value = f"{r['label']} {r['commensurability'] or ''} ({r['map_note']})"


def on_click(event):
    # a click in the section starts a new orbit there (needs an interactive backend)
    if event.inaxes is ax and event.xdata is not None:
        sliders["theta0"].value = float(event.xdata)
        sliders["omega0"].value = float(event.ydata)


fig.canvas.mpl_connect("button_press_event", on_click)
controls = w.interactive(update, **sliders)
w.VBox([controls, verdict]);
