"""Exploration of the reconstruction questions Q1/Q2 of docs/static_method.md, §5 Reconstruction questions (not part of the tests).

For each candidate rule set (overrides of the ``[static]``/``[materials]`` config) this prints the grid optimum
(0.25 cm grid, widths at the lower bounds) per panel class at 17 t, the two smallest SFs there, t1/t2 at 15 and
30 t, and the worst normalised Table 5 error max(|Δt1|/1 cm, |Δt2|/2 cm, |ΔCO2|/3 %).

Run one family (all candidates together take tens of minutes):
    .venv/bin/python benchmarks/explore_static_rules.py --match Q1            # the Q1 candidates
    .venv/bin/python benchmarks/explore_static_rules.py --no-trends --match S-  # sensitivities of the default
    .venv/bin/python benchmarks/explore_static_rules.py NAME [NAME ...]
The findings are summarised in docs/static_method.md §5.  The candidates below are defined as overrides of the
current defaults, so families written before the default changed (e.g. "panel-bradbury-g*") now also inherit
the constructive minimum unless they switch it off.
"""

from __future__ import annotations

import sys

import numpy as np

from slabtrack.config import load_config
from slabtrack.static.chain import CHECK_NAMES, StaticChain

TABLE5 = {"C25/30": (19, 26, 137), "C40/50": (18, 15, 147), "C50/60": (18, 9.0, 152)}
T1 = np.arange(0.05, 0.40 + 1e-9, 0.0025)
T2 = np.arange(0.0, 0.80 + 1e-9, 0.0025)
G1, G2 = np.meshgrid(T1, T2, indexing="ij")


def grid_optimum(cfg, cls, axle):
    ch = StaticChain(cfg.static, cfg.materials, cls, axle)
    r = ch.evaluate(G1, G2)
    sf = np.stack([r[f"sf_{n}"] for n in CHECK_NAMES])
    ok = sf.min(axis=0) >= 1.0
    co2 = np.where(ok, ch.co2(G1, G2), np.inf)
    i = np.unravel_index(np.argmin(co2), co2.shape)
    if not np.isfinite(co2[i]):
        return None
    order = np.argsort(sf[(slice(None),) + i])
    lim = "+".join(CHECK_NAMES[k].replace("roadbed_", "rb_").replace("panel_", "p_").replace("longitudinal", "L")
                   .replace("lateral", "T").replace("bottom", "b").replace("top", "t").replace("min_thickness", "min")
                   for k in order[:2])
    return G1[i], G2[i], co2[i], lim


def run(name, over):
    cfg = load_config(None, over)
    line = [f"{name:28s}"]
    errs = []
    for cls, (t1p, t2p, cp) in TABLE5.items():
        o = grid_optimum(cfg, cls, 17000)
        if o is None:
            line.append(f"{cls}: infeasible")
            errs.append(99)
            continue
        t1, t2, c, lim = o
        o15, o30 = (grid_optimum(cfg, cls, 15000), grid_optimum(cfg, cls, 30000)) if TRENDS else (None, None)
        tr = "" if o15 is None or o30 is None else f" 15t:{100*o15[0]:.1f}/{100*o15[1]:.1f} 30t:{100*o30[0]:.1f}/{100*o30[1]:.1f}"
        line.append(f"{cls}: {100*t1:.2f}/{100*t2:.2f} {c:.1f} [{lim}]{tr}")
        errs += [abs(100 * t1 - t1p), abs(100 * t2 - t2p) / 2, abs(c / cp - 1) / 0.03]
    print(" | ".join(line), f"| worst-normalised-error {max(errs):.2f}", flush=True)


GPa, MPa = 1e9, 1e6
TRENDS = "--no-trends" not in sys.argv
if not TRENDS:
    sys.argv.remove("--no-trends")
CANDIDATES: dict[str, dict] = {
    # Q1 baseline: no temperature -> t1 runs to the scan limit (docs/static_method.md Q1; docs/verification.md S24)
    "no-temperature": {"static": {"temperature": {"acts_on": "none"}}},
    "panel-bradbury-default": {},
    "panel-restrained": {"static": {"temperature": {"model": "restrained"}}},
    "composite-bradbury": {"static": {"temperature": {"acts_on": "composite"}}},
}
for g in (20, 30, 40, 50, 60):
    CANDIDATES[f"panel-bradbury-g{g}"] = {"static": {"temperature": {"positive_gradient": g, "negative_gradient": g / 2}}}
for E in (2, 5, 10, 15):
    for f in (0.5, 1.0, 1.5):
        CANDIDATES[f"no-T-Er{E}-fr{f}"] = {
            "static": {"temperature": {"acts_on": "none"}},
            "materials": {"roadbed": {"E": E * GPa, "f_flex": f * MPa}},
        }

for g in (60, 90, 120):
    for E in (5, 10, 20):
        CANDIDATES[f"panelT-compBrad-g{g}-Er{E}"] = {
            "static": {"temperature": {"positive_gradient": g, "negative_gradient": g / 2, "bradbury_stiffness": "composite"}},
            "materials": {"roadbed": {"E": E * GPa}},
        }
        CANDIDATES[f"panelT-layerBrad-g{g}-Er{E}"] = {
            "static": {"temperature": {"positive_gradient": g, "negative_gradient": g / 2, "bradbury_stiffness": "layer"}},
            "materials": {"roadbed": {"E": E * GPa}},
        }

for dT in (6, 8, 10, 12, 15):
    for br in ("layer", "composite"):
        for E in (5, 10):
            CANDIDATES[f"dT{dT}-{br}-Er{E}"] = {
                "static": {"temperature": {"load": "difference", "positive_difference": dT,
                                           "negative_difference": dT / 2, "bradbury_stiffness": br}},
                "materials": {"roadbed": {"E": E * GPa}},
            }

for dT in (0, 5, 10, 15):
    for kf in (1, 10):
        for E in (5, 10):
            CANDIDATES[f"panelplate-dT{dT}-k{kf}-Er{E}"] = {
                "static": {"slab": {"plate": "panel", "support_factor": kf},
                           "temperature": {"acts_on": "panel" if dT else "none", "load": "difference",
                                           "positive_difference": dT, "negative_difference": dT / 2,
                                           "bradbury_stiffness": "layer"}},
                "materials": {"roadbed": {"E": E * GPa}},
            }

# family "detailing minimum + panel temperature" (docs/static_method.md Q1/Q2): t_min 0.18 m, gradient in the
# panel (g- = g+/2), composite slab model, fixed roadbed (E_r, f_r)
for g in (45, 60, 75, 90):
    for br in ("layer", "composite"):
        for E in (3, 5, 10):
            for f in (0.5, 1.0, 2.0):
                CANDIDATES[f"tmin18-g{g}-{br}-Er{E}-fr{f}"] = {
                    "static": {"panel_min_thickness": 0.18, "slab": {"plate": "composite"},
                               "temperature": {"load": "gradient", "positive_gradient": g, "negative_gradient": g / 2,
                                               "bradbury_stiffness": br}},
                    "materials": {"roadbed": {"E": E * GPa, "f_flex": f * MPa}},
                }

# family "constructive minimum + fixed temperature difference (K) in the panel" (EN 1991-1-5 style ΔT_M)
for dT in (8, 10, 12, 15, 18):
    for E in (5, 10):
        CANDIDATES[f"tmin18-dT{dT}-composite-Er{E}"] = {
            "static": {"panel_min_thickness": 0.18,
                       "temperature": {"load": "difference", "positive_difference": dT, "negative_difference": dT / 2,
                                       "bradbury_stiffness": "composite"}},
            "materials": {"roadbed": {"E": E * GPa}},
        }

# Q1 candidates, each on top of the default rule set (docs/static_method.md, table "Q1")
CANDIDATES["Q1-default"] = {}
CANDIDATES["Q1-default-no-min"] = {"static": {"panel_min_thickness": 0.0}}
CANDIDATES["Q1a-panel-plate-k1"] = {"static": {"panel_min_thickness": 0.0, "slab": {"plate": "panel"}}}
CANDIDATES["Q1a-panel-plate-k10"] = {"static": {"panel_min_thickness": 0.0,
                                                "slab": {"plate": "panel", "support_factor": 10.0}}}
CANDIDATES["Q1b-panel-T-layer-dT15"] = {"static": {"panel_min_thickness": 0.0,
                                                   "temperature": {"bradbury_stiffness": "layer"}}}
CANDIDATES["Q1b-panel-T-gradient"] = {"static": {"panel_min_thickness": 0.0, "temperature": {"load": "gradient"}}}
CANDIDATES["Q1c-lateral-beff-a"] = {"static": {"panel_min_thickness": 0.0,
                                               "lateral": {"effective_width": "seat_spacing"}}}
CANDIDATES["Q1d-no-bond"] = {"static": {"panel_min_thickness": 0.0, "bond": "none"}}

# sensitivities of the default rule set (Q2-Q5, Q8)
SENS = {
    "Er5": {"materials": {"roadbed": {"E": 5 * GPa}}},
    "Er15": {"materials": {"roadbed": {"E": 15 * GPa}}},
    "fr1.0": {"materials": {"roadbed": {"f_flex": 1.0 * MPa}}},
    "fr2.5": {"materials": {"roadbed": {"f_flex": 2.5 * MPa}}},
    "g10": {"static": {"load": {"g": 10.0}}},
    "bogie": {"static": {"load": {"wheels": "bogie"}}},
    "mid-span": {"static": {"load": {"wheel_position": "mid_span"}}},
    "slab-off": {"static": {"slab": {"enabled": False}}},
    "beff-a": {"static": {"lateral": {"effective_width": "seat_spacing"}}},
    "T-gradient-0.09": {"static": {"temperature": {"load": "gradient"}}},
    "T-layer-bradbury": {"static": {"temperature": {"bradbury_stiffness": "layer"}}},
    "T-none": {"static": {"temperature": {"acts_on": "none"}}},
    "size-effect": {"static": {"strength": {"panel_size_effect": True}}},
    "fctk": {"static": {"strength": {"panel_basis": "f_ctk_005"}}},
    "kp25": {"static": {"rail": {"pad_stiffness": 25e6}}},
    "kp40": {"static": {"rail": {"pad_stiffness": 40e6}}},
}
for k, v in SENS.items():
    CANDIDATES[f"S-{k}"] = v

if __name__ == "__main__":
    if sys.argv[1:2] == ["--match"]:
        sys.argv = [sys.argv[0]] + [n for n in CANDIDATES if sys.argv[2] in n]
    names = sys.argv[1:] or list(CANDIDATES)
    for n in names:
        run(n, CANDIDATES[n])
