"""Draw the machine from its URDF: ``docs/machine_urdf.png``, a side view at a scenario's pose.

The URDF is :func:`tipover_core.description.urdf`; yourdfpy loads it and gives each link's pose
in ``odom`` at the joint values of :func:`tipover_core.description.joint_positions` (the model's
static equilibrium at the scenario's initial arm pose). Every box visual is drawn as its
outline projected on the x–z plane (REP-103: x forward, z up; seen from the machine's right
side, y away from the viewer), with the frames' origins marked.

Run: ``python docs/render_machine_urdf.py [--scenario pick_and_place] [--output PATH]``.
"""

from __future__ import annotations

import argparse
import io
import itertools
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only, no display
import matplotlib.pyplot as plt
import numpy as np
import yourdfpy

from tipover_core import description
from tipover_core.scenarios import load_scenario

COLOURS = {"base_link": "#f2b134", "tracks_link": "#555555", "boom_link": "#4f86c6",
           "stick_link": "#6fb06f", "grapple_link": "#a05195"}  # fmt: skip


def box_corners(size: np.ndarray) -> np.ndarray:
    """The 8 corners of a box of ``size`` (3,) [m] centred at the origin, shape (8, 4)."""
    half = 0.5 * np.asarray(size)
    corners = np.array(list(itertools.product(*[(-h, h) for h in half])))
    return np.hstack([corners, np.ones((8, 1))])


def render(scenario_name: str, output: Path) -> None:
    """Write the side view of ``scenario_name``'s machine at its initial pose to ``output``."""
    scenario = load_scenario(scenario_name)
    model = scenario.model()
    q = model.static_equilibrium(scenario.q4, scenario.q5)
    urdf = yourdfpy.URDF.load(io.StringIO(description.urdf(model)), load_meshes=False,
                              build_scene_graph=True)  # fmt: skip
    positions = description.joint_positions(model, q, 1)
    urdf.update_cfg({name: positions[name] for name in urdf.actuated_joint_names})
    fig, ax = plt.subplots(figsize=(10, 5.5))
    for link_name, link in urdf.link_map.items():
        pose = urdf.get_transform(link_name, description.GROUND_FRAME)
        for visual in link.visuals:
            if visual.geometry.box is None:
                continue
            origin = visual.origin if visual.origin is not None else np.eye(4)
            pts = (pose @ origin @ box_corners(visual.geometry.box.size).T).T
            # the outline of the x-z projection: the convex hull of the corners' (x, z)
            xz = pts[:, [0, 2]]
            centre = xz.mean(axis=0)
            order = np.argsort(np.arctan2(xz[:, 1] - centre[1], xz[:, 0] - centre[0]))
            ax.fill(*xz[order].T, color=COLOURS.get(link_name, "#999999"), alpha=0.55,
                    edgecolor="black", linewidth=0.8)  # fmt: skip
        x, _, z = pose[:3, 3]
        # massless links at the base or grapple origin would print over those labels
        if link_name not in ("base_x_link", "base_heave_link", "tracks_link", "payload_link"):
            ax.plot(x, z, "k+", markersize=8)
            ax.annotate(link_name, (x, z), textcoords="offset points", xytext=(4, 4),
                        fontsize=8)  # fmt: skip
    ax.axhline(0.0, color="#8b5a2b", linewidth=2)
    ax.set_aspect("equal")
    ax.set_xlabel("x in odom [m] (forward)")
    ax.set_ylabel("z in odom [m] (up)")
    ax.set_title(f"log loader from its URDF (yourdfpy FK): {scenario_name}, initial pose "
                 f"q4 = {scenario.q4:.2f} rad, q5 = {scenario.q5:.2f} rad")  # fmt: skip
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(output, dpi=110)
    plt.close(fig)


def main() -> None:
    """Parse the command line and render."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="pick_and_place")
    parser.add_argument("--output", type=Path,
                        default=Path(__file__).resolve().parent / "machine_urdf.png")  # fmt: skip
    args = parser.parse_args()
    render(args.scenario, args.output)


if __name__ == "__main__":
    main()
