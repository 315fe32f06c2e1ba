"""Examples shown at the end of every command's ``--help`` (one home; tests/test_cli_help.py parses each
example against its command, so an example cannot name an option that does not exist), and the last
touches of the help screens: flags show no ``<bool>`` placeholder."""

from __future__ import annotations

from typing import Any

#: Command path (as typed after ``slabtrack``) → example command lines.
EXAMPLES: dict[str, tuple[str, ...]] = {
    "check": ("slabtrack check --panel-class C25/30 --t1 0.19 --t2 0.26",
              "slabtrack check --t1 0.30 --single-layer --axle-load-t 22.5 --json"),
    "optimise": ("slabtrack optimise", "slabtrack optimise --axle-load-t 25 --json"),
    "feasibility-map": ("slabtrack feasibility-map --axle-load-t 17 --out fig6 --points 100",),
    "axle-load-study": ("slabtrack axle-load-study --out fig7 --min-t 15 --max-t 30 --step-t 1",),
    "rc": ("slabtrack rc check --moment-kNm 9.72 --restraint full",),
    "rc stiffness": ("slabtrack rc stiffness --panel-class C25/30 --t1 0.19",),
    "rc check": ("slabtrack rc check --moment-kNm 9.72 --restraint full --term long",
                 "slabtrack rc check --moment 9720 --state II --json"),
    "rc min-steel": ("slabtrack rc min-steel --moment-kNm 9.72 --restraint full",),
    "rc equivalent": ("slabtrack rc equivalent --panel-class C25/30 --t1 0.19 --json",),
    "rc studies": ("slabtrack rc studies --out rc_studies", "slabtrack rc studies --out rc --no-plots"),
    "modes": ("slabtrack modes --model 2d --json", "slabtrack modes --model 3d --fmax 500"),
    "receptance": ("slabtrack receptance --out receptance --model 2d",
                   "slabtrack receptance --out rec --regression --x 9.28 --f-max 1000"),
    "export-vtk": ("slabtrack export-vtk --out vtk --modes 1,2,3",),
    "simulate": ("slabtrack simulate --model 2d --track-class C --speed-kmh 250 --seed 1 --json",
                 "slabtrack simulate --track-class B --speed-kmh 300 --out run1 --plot run1/contact.png"),
    "contact-study": ("slabtrack contact-study --out fig8 --model 2d --realisations 5",
                      "slabtrack contact-study --out quick --model 2d --realisations 2 --speeds-kmh 250 --classes AE"),
    "stress": ("slabtrack stress --track-class C --speed-kmh 250 --out stress",),
    "thickness-study": ("slabtrack thickness-study --out fig12",),
    "study": ("slabtrack study --config examples/sweep.toml --out sweep",
              "slabtrack study --config examples/sweep.toml --serial --json"),
    "results": ("slabtrack results sweep", "slabtrack results sweep --where task=simulate --csv summary.csv"),
    "reproduce": ("slabtrack reproduce --out report --quick",),
    "design": ("slabtrack design --out design --quick",),
    "cache": ("slabtrack cache path", "slabtrack cache list", "slabtrack cache clear --yes"),
    "cache path": ("slabtrack cache path",),
    "cache list": ("slabtrack cache list", "slabtrack cache list --json"),
    "cache clear": ("slabtrack cache clear --yes", "slabtrack cache clear --older-than-days 30 --yes"),
}


def epilog(path: str) -> str | None:
    """The ``Examples`` block of a command's help (rich help keeps one line per paragraph)."""
    lines = EXAMPLES.get(path)
    return None if not lines else "Examples:\n\n" + "\n\n".join(f"  {line}" for line in lines)


def _no_flag_metavar(command: Any) -> None:
    for p in command.params:
        if getattr(p, "is_flag", False):
            p.metavar = ""
    get_help_option = command.get_help_option

    def help_option(ctx: Any) -> Any:
        opt = get_help_option(ctx)
        if opt is not None:
            opt.metavar = ""
        return opt

    command.get_help_option = help_option  # type: ignore[method-assign]


def walk(command: Any, path: str = "") -> list[tuple[str, Any]]:
    """Every (path, command) below ``command`` (the root has path "")."""
    out = [(path, command)]
    for name, sub in getattr(command, "commands", {}).items():
        out += walk(sub, f"{path} {name}".strip())
    return out


def polish(root: Any) -> Any:
    """Add the examples and drop the flags' placeholder on every command of ``root``."""
    for path, cmd in walk(root):
        if path and cmd.epilog is None:
            cmd.epilog = epilog(path)
        _no_flag_metavar(cmd)
    return root
