"""Run every object of the library (scenarios/objects/*.toml) and print its success table in
Markdown (docs/objects.md holds the last one): ``python -m tools.library [OUT] [--sheet PNG]``.

Each row is one run with every key but the object's defaulted: the approach, the grasp type and
the fingers the planner chose, the grip from the load, and the verdict with its first reason.
``--sheet PNG``: the same runs also render their video (MuJoCo's renderer, headless through EGL or
OSMesa), and the last frame of each, the hand holding the object at the end of its hold (the
perturbation trials come after it, unrendered), goes into a contact sheet with the row's verdict
(the README's docs/img/objects.png).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from tools.options import checked, output_dir

ROOT = Path(__file__).resolve().parents[1]


def contact_sheet(runs: list[tuple[str, str, Path]], path: Path, columns: int = 4) -> None:
    """The last frame of each run's video.gif, titled, in a grid, as one PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from PIL import Image

    rows = -(-len(runs) // columns)
    fig, axes = plt.subplots(rows, columns, figsize=(3.2 * columns, 2.7 * rows), squeeze=False)
    for ax in axes.flat:
        ax.axis("off")
    for ax, (name, title, video) in zip(axes.flat, runs):
        with Image.open(video) as im:
            im.seek(getattr(im, "n_frames", 1) - 1)  # the end of the hold
            ax.imshow(np.asarray(im.convert("RGB")))
        ax.set_title(f"{name}\n{title}", fontsize=9)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=80)
    plt.close(fig)


def main(argv: list[str]) -> int:
    code = checked(argv, __doc__, "tools.library", "python -m tools.library [OUT] [--sheet PNG]", ("--sheet",))
    if code is not None:
        return code
    sheet = None
    if "--sheet" in argv:
        k = argv.index("--sheet")
        if k + 1 >= len(argv):
            print("--sheet needs the PNG file to write", file=sys.stderr)
            return 2
        sheet = Path(argv[k + 1])
        argv = argv[:k] + argv[k + 2:]
    if sheet is not None:  # the GL backend is chosen before MuJoCo's first import (handsim.io.gl)
        from handsim.io.gl import RenderingUnavailable, select_backend

        try:
            select_backend()
        except RenderingUnavailable as exc:
            print(exc, file=sys.stderr)
            return 2
    from handsim.runner import run_scenario

    out = output_dir(argv, "library-")
    rows = []
    frames = []
    for path in sorted((ROOT / "scenarios" / "objects").glob("*.toml")):
        s = run_scenario(path, out / path.stem, show_progress=False, force=True, video=sheet is not None).summary
        g, o, m = s.get("grasp", {}), s["object"], s.get("metrics") or {}
        ext = " × ".join(f"{100 * e:.1f}" for e in sorted(o.get("extents_m", []), reverse=True))
        lift_turn = m.get("rotation_during_lift_rad")
        rows.append((path.stem, ext, f"{1e3 * o['mass_kg']:.0f}", str(o.get("collision_pieces", "")), g.get("approach", "—"),
                     g.get("type", "—"), ", ".join(g.get("fingers", [])), f"{g.get('grip_force_n', 0):.2f}",
                     f"{1e3 * (m.get('slip_during_lift_m') or 0):.1f}",
                     f"{np.degrees(lift_turn):.1f}" if lift_turn is not None else "—",
                     "ok" if s["ok"] else "FAILED: " + s["reasons"][0].split(" (")[0]))
        print(f"{path.stem}: {rows[-1][-1]}", file=sys.stderr, flush=True)
        frames.append((path.stem, f"{g.get('type', '—')}, {'ok' if s['ok'] else 'FAILED'}", out / path.stem / "video.gif"))
    head = ("object", "extents [cm]", "mass [g]", "pieces", "approach", "grasp", "fingers", "grip [N/finger]",
            "lift slip [mm]", "lift turn [°]", "verdict")
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for r in rows:
        print("| " + " | ".join(r) + " |")
    print(f"\n{sum(r[-1] == 'ok' for r in rows)} of {len(rows)} ok")
    if sheet is not None:
        contact_sheet(frames, sheet)
        print(f"contact sheet: {sheet}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
