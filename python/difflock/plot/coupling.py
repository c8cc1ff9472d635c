"""Fig. 2.10: coupling between the shaft speeds against k (coupling.json of the study).
"""

from __future__ import annotations

from pathlib import Path

from . import _common as C


def fig_coupling(study: Path, out: Path) -> list[str]:
    """Fig. 2.10: coupling ratios against k = J_e^eqv / J_w."""
    data = C.load_json(study / "coupling.json")
    for key in ("k", "open_ratio", "locked_beta_ratio", "locked_delta_ratio"):
        if key not in data:
            raise C.MissingData(f"coupling.json has no '{key}'")
    plt = C.plt()
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.6))
    ax[0].plot(data["k"], data["open_ratio"], color="tab:blue", label=r"$\beta_O/\gamma_O$")
    ax[0].set_title("(a) all differentials open")
    ax[1].plot(data["k"], data["locked_beta_ratio"], color="tab:blue", label=r"$\beta_L/\gamma_L$")
    ax[1].plot(data["k"], data["locked_delta_ratio"], color="tab:orange", label=r"$\delta/\gamma_L$")
    ax[1].set_title("(b) IA differential locked")
    notes = []
    for name, kval in (data.get("markers") or {}).items():
        for a in ax:
            a.axvline(kval, color="grey", ls=":", lw=1)
            a.annotate(name, (kval, 0.5), xycoords=("data", "axes fraction"), rotation=90,
                       fontsize=7, color="grey", ha="right", va="center")
        notes.append(f"{name}: k = {kval:.3g}")
    for a in ax:
        a.set_xscale("log")
        a.set_xlabel(r"$k = J_e^{eqv}/J_w$")
        a.set_ylabel("coupling ratio")
        a.grid(True, alpha=0.3)
        a.legend()
    C.save(fig, out)
    return notes


def figures() -> list:
    """The report's figures of this family: (Figure, draw(study, out) -> notes)."""
    return [(C.Figure("fig2_10_coupling", "Fig. 2.10: coupling against k",
                      "Coupling between shaft speeds as a function of k = J_e^eqv/J_w (from coupling.json)."),
             fig_coupling)]
