"""Make the README's pictures from real runs: ``make figures`` (needs the 'docs' extra).

    python docs/make_figures.py [--out docs/img]

Runs the scenarios headless: screenshots of their recordings in rerun's real viewer (headless;
Vulkan), the grasps' frames and the cylinder's animation from their videos, the equivalents of the
paper's Fig. 4 (fingertip x, y: desired and simulated) and Fig. 5 (joint angles) plotted from its
recording, and frames of the
finger with MuJoCo's offscreen renderer (EGL or OSMesa on a headless machine; without either it
exits 2 with one line naming what to install).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from handsim.io.gl import RenderingUnavailable, select_backend

try:  # before MuJoCo is imported, which fixes the OpenGL backend
    select_backend()
except RenderingUnavailable as exc:
    print(f"make_figures: error: {exc}", file=sys.stderr)
    sys.exit(2)

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from handsim.io.recording import read_recording  # noqa: E402
from handsim.io.render import Camera  # noqa: E402
from handsim.paths import SCENARIOS_DIR  # noqa: E402
from handsim.physics.simulation import Simulation  # noqa: E402
from handsim.runner import run_scenario  # noqa: E402


def series(rec: dict, entity: str) -> tuple[np.ndarray, np.ndarray]:
    t, v = rec[entity]["Scalars:scalars"]
    return t, np.array([x[0] for x in v])


def paper_figures(out: Path) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        outcome = run_scenario(SCENARIOS_DIR / "paper_curve.toml", Path(tmp) / "run", show_progress=False)
        rec = read_recording(outcome.recording)
    summary = outcome.summary
    t_ik = [t["t_assigned_s"] for t in summary["targets"]]

    fig, ax = plt.subplots(figsize=(7, 3.6))
    for name, style, label in (("x_desired", "--", "(i) $x_f^d$"), ("x_actual", "-", "(ii) $x_f^a$ (MuJoCo)"),
                               ("y_desired", "--", "(iii) $y_f^d$"), ("y_actual", "-", "(iv) $y_f^a$ (MuJoCo)")):
        t, v = series(rec, f"/plots/fig4/{name}")
        ax.plot(t, v * 1e3, style, label=label, lw=1.4)
    for axis in ("x", "y"):
        t, v = series(rec, f"/plots/fig4/{axis}_ik_done")
        ax.plot(t, v * 1e3, "o", mfc="none", mec="k", ms=5, label="IK completed" if axis == "x" else None)
    ax.set_xlabel("simulated time [s]")
    ax.set_ylabel("fingertip position [mm]")
    ax.set_title("Fig. 4 equivalent: eq. (10) tracked by the simulated finger")
    ax.legend(fontsize=8, ncol=2)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "paper_fig4.png", dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 3.6))
    for k, label in enumerate(("(i) $\\theta_1$ MCP", "(ii) $\\theta_2$ PIP", "(iii) $\\theta_3$ DIP")):
        t, v = series(rec, f"/plots/fig5/theta{k + 1}")
        line, = ax.plot(t, v, label=label, lw=1.4)
        ax.plot(t_ik, [tg["theta"][k] for tg in summary["targets"]], "o", mfc="none", mec=line.get_color(), ms=5)
    ax.set_xlabel("simulated time [s]")
    ax.set_ylabel("joint angle [rad]")
    ax.set_title("Fig. 5 equivalent: joint angles (circles: the neural IK's solutions)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "paper_fig5.png", dpi=110)
    plt.close(fig)

    sim = Simulation(summary["model"])
    frames = []
    with Camera(sim.model, 320, 240, camera="side") as cam:
        for i in (0, 10, 20):
            sim.data.qpos[sim._qadr[0]] = summary["targets"][i]["sim_joint_angles"]
            mujoco.mj_forward(sim.model, sim.data)
            frames.append(cam.render(sim.data))
    plt.imsave(out / "paper_finger_frames.png", np.concatenate(frames, axis=1))
    print(f"wrote {out / 'paper_fig4.png'}, {out / 'paper_fig5.png'}, {out / 'paper_finger_frames.png'}")


def grasp_figures(out: Path) -> None:
    """Each grasp at the end of the descent, the squeeze and the hold, from the scenes' opposition
    camera (the thumb opposing the fingers), taken from the run's own video; the cylinder's video
    itself is the README's animation."""
    import shutil

    from PIL import Image

    rows = []
    for name in ("power_grasp_cylinder", "pinch_sphere", "box_grasp"):
        with tempfile.TemporaryDirectory() as tmp:
            outcome = run_scenario(SCENARIOS_DIR / f"{name}.toml", Path(tmp) / "run", video=True, show_progress=False)
            gif = Image.open(outcome.out_dir / "video.gif")
            ends = {r["phase"]: r["t_end_s"] for r in outcome.summary["targets"]}
            frames = []
            for phase in ("descend", "squeeze", "hold"):
                gif.seek(min(gif.n_frames - 1, int(round(ends[phase] * 10)) - 1))  # 10 frames per simulated second
                frames.append(np.array(gif.convert("RGB").resize((427, 320))))
            if name == "power_grasp_cylinder":
                shutil.copy(outcome.out_dir / "video.gif", out / "grasp_cylinder.gif")
        rows.append(np.concatenate(frames, axis=1))
        print(f"{name}: ok={outcome.summary['ok']} lift {outcome.summary['metrics']['lift_m'] * 1e3:.1f} mm")
    plt.imsave(out / "grasps.png", np.concatenate(rows, axis=0))
    print(f"wrote {out / 'grasps.png'}, {out / 'grasp_cylinder.gif'}")


def viewer_figures(out: Path) -> None:
    """What a user sees in rerun's viewer (the real one, headless): the paper's finger with the
    Figs. 4-5 plots, and the cylinder grasp at the end of its hold."""
    from handsim.io.playback import HeadlessViewer

    with tempfile.TemporaryDirectory() as tmp, HeadlessViewer(size=(1600, 1000)) as viewer:
        for name, png in (("paper_curve", "viewer_paper.png"), ("power_grasp_cylinder", "viewer_grasp.png")):
            outcome = run_scenario(SCENARIOS_DIR / f"{name}.toml", Path(tmp) / name, show_progress=False)
            state = viewer.open(outcome.recording)
            viewer.seek("end", state)
            viewer.screenshot(out / png)
            print(f"wrote {out / png}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=Path(__file__).parent / "img")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    paper_figures(args.out)
    grasp_figures(args.out)
    viewer_figures(args.out)


if __name__ == "__main__":
    main()
