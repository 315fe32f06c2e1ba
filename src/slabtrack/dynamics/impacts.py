"""Wheel-impact forces of a passage over wheel defects: P1 and P2 per wheel and impact (docs/dynamics.md,
"Wheel defects").

* An impact is one passage of a defect's centre over the rail: the contact of the defective wheel at
  x_c = position + kπD (k = 0, 1, …), counted when x_c lies in the evaluation window and the whole
  impact window was simulated.
* Impact window: the contact from x_c − e (e the arc half-extent of the defect: where the wheel starts
  to leave its round path) to x_c + e + V·:data:`IMPACT_WINDOW_S`.
* **P1**: the peak of the unfiltered contact force in that window (the high-frequency impact of the
  unsprung mass and the rail on the Hertz spring).
* **P2**: the peak, in the same window, of the contact force low-pass filtered at :data:`P2_CUTOFF_HZ`
  (4th-order Butterworth forward and backward, ``scipy.signal.sosfiltfilt``: zero phase, |H|² −6 dB
  at the cut-off).  P2 is the lower-frequency force of the unsprung mass bouncing on the track
  stiffness, in the band 30–90 Hz [Jenkins, Stephenson, Clayton, Morland & Lyon, "The effect of track
  and vehicle parameters on wheel/rail vertical dynamic forces", Railway Engineering Journal 3 (1974)];
  the cut-off sits above that band and below the P1 range (0.5–1 kHz in the same source) [assumption:
  the value of the cut-off].
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from slabtrack.dynamics.interaction import Passage

#: Low-pass cut-off of the P2 force, Hz (module docstring).
P2_CUTOFF_HZ = 100.0
#: Order of the Butterworth low-pass, applied forward and backward.
P2_FILTER_ORDER = 4
#: Length of the impact window after the defect has passed, s: the P2 peak of the 30–90 Hz response comes
#: a quarter period (3–8 ms) after the impact.
IMPACT_WINDOW_S = 0.010


@dataclass(frozen=True)
class WheelImpact:
    """One impact: wheel (contact name), x of the defect centre at the impact (m), P1 and P2 (N), and the
    time of P1 (s)."""

    wheel: str
    position: float
    p1_N: float
    p2_N: float
    t_p1_s: float
    defect: str


def lowpass(force: np.ndarray, time_step: float, cutoff_hz: float = P2_CUTOFF_HZ) -> np.ndarray:
    """The force history low-pass filtered at ``cutoff_hz`` (Hz; zero-phase Butterworth, module docstring)."""
    from scipy.signal import butter, sosfiltfilt

    sos = butter(P2_FILTER_ORDER, cutoff_hz, fs=1.0 / time_step, output="sos")
    return sosfiltfilt(sos, force, axis=0)


def wheel_impacts(passage: Passage) -> list[WheelImpact]:
    """P1 and P2 of every complete impact of the passage's defects (module docstring); [] without defects
    or with defects that have no centre (polygons, measured profiles)."""
    d = passage.defects
    if d is None or not d.sites:
        return []
    t, x, F = passage.t, passage.contact_x, passage.contact_force
    h = float(t[1] - t[0])
    speed = float((x[-1, 0] - x[0, 0]) / (t[-1] - t[0]))
    C = d.circumference
    filtered: dict[int, np.ndarray] = {}
    out = []
    for site in d.sites:
        j = site.contact
        xj = x[:, j]
        ev = xj[passage.eval_mask[:, j]]
        lo, hi = (float(ev.min()), float(ev.max())) if ev.size else (float(xj.min()), float(xj.max()))
        after = site.half_extent + speed * IMPACT_WINDOW_S
        for k in range(int(np.floor((lo - site.position) / C)), int(np.ceil((hi - site.position) / C)) + 1):
            xc = site.position + k * C
            if not (lo <= xc <= hi and xj[0] <= xc - site.half_extent and xc + after <= xj[-1]):
                continue
            win = (xj >= xc - site.half_extent) & (xj <= xc + after)
            if j not in filtered:
                filtered[j] = lowpass(F[:, j], h)
            i1 = int(np.argmax(np.where(win, F[:, j], -np.inf)))
            out.append(WheelImpact(passage.contact_names[j], float(xc), float(F[i1, j]),
                                   float(np.max(filtered[j][win])), float(t[i1]), site.label))
    return out


def impact_summary(passage: Passage) -> dict[str, Any]:
    """``wheel_impacts`` (wheel, position, P1, P2 per impact) and the maxima ``p1_N``, ``p2_N`` over them (N;
    None without impacts), for the JSON outputs."""
    imp = wheel_impacts(passage)
    return {"wheel_impacts": [asdict(i) for i in imp],
            "p1_N": max((i.p1_N for i in imp), default=None),
            "p2_N": max((i.p2_N for i in imp), default=None),
            "p2_cutoff_hz": P2_CUTOFF_HZ, "impact_window_s": IMPACT_WINDOW_S}


def plot_impacts(passage: Passage, path: str | Path | None = None, *, axes: Any = None) -> Any:
    """The contact force around each impact (unfiltered and low-pass filtered at :data:`P2_CUTOFF_HZ`)
    with P1 and P2 marked, one panel per impact (at most 6), force in kN against the time from the impact
    (ms).

    Parameters
    ----------
    passage : Passage
        A passage with wheel defects.
    path : str or Path, optional
        PNG file to write; nothing is written without it.
    axes : sequence of matplotlib Axes, optional
        One axes per impact to draw into (a new figure otherwise).

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on (the backend is never switched)."""
    from slabtrack.io.figures import save_png, subplots

    imp = wheel_impacts(passage)[:6]
    n = max(1, len(imp))
    if axes is None:
        fig, axes = subplots(n, 1, figsize=(6.5, 2.3 * n), squeeze=False)
    else:
        axes = np.asarray(axes, dtype=object).reshape(-1, 1)
        if axes.shape[0] < n:
            raise ValueError(f"axes: {n} impacts need {n} axes, got {axes.shape[0]}")
        fig = axes[0, 0].figure
    t, h = passage.t, float(passage.t[1] - passage.t[0])
    speed = float((passage.contact_x[-1, 0] - passage.contact_x[0, 0]) / (t[-1] - t[0]))
    for ax, i in zip(axes[:, 0], imp, strict=False):
        j = passage.contact_names.index(i.wheel)
        t0 = float(np.interp(i.position, passage.contact_x[:, j], t))
        win = (t >= t0 - 0.004) & (t <= t0 + IMPACT_WINDOW_S + 0.004)
        F, Ff = passage.contact_force[:, j], lowpass(passage.contact_force[:, j], h)
        ax.plot((t[win] - t0) * 1e3, F[win] / 1e3, lw=0.7, label="contact force")
        ax.plot((t[win] - t0) * 1e3, Ff[win] / 1e3, lw=1.0, label=f"low-pass {P2_CUTOFF_HZ:g} Hz")
        ax.axhline(i.p2_N / 1e3, color="C1", ls=":", lw=0.8)
        ax.plot([(i.t_p1_s - t0) * 1e3], [i.p1_N / 1e3], "v", color="C3", label=f"P1 {i.p1_N / 1e3:.0f} kN")
        ax.text(0.99, 0.05, f"P2 {i.p2_N / 1e3:.0f} kN", transform=ax.transAxes, ha="right", fontsize=7)
        ax.set_title(f"wheel {i.wheel}, impact at x = {i.position:.2f} m ({speed * 3.6:.0f} km/h)", fontsize=8)
        ax.set_ylabel("F [kN]")
        ax.legend(fontsize=6, loc="upper right")
    axes[-1, 0].set_xlabel("time from the impact [ms]")
    if path is not None:
        fig.tight_layout()
        save_png(fig, path, dpi=120)
    return fig
