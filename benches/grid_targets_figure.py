"""The figure of the mismatch grid's target cells (docs/mismatch_targets.png): per arm,
detection probability (over every faulty run, and over the structurally detectable modes)
and isolation accuracy of each residual model and decision, against the issue's targets
(0.97, 0.95).

Usage: ``python benches/grid_targets_figure.py OUT.png SUMMARY.json [SUMMARY.json ...]``,
each ``summary.json`` written by ``faultarm grid`` (``grid_example.toml`` or
``grid_targets.toml``); the target cells are those at 5 % model error with the published
friction in the plant.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

MODELS = ("nominal", "friction_unmodelled", "identified")
DECISIONS = ("fixed", "adaptive", "sequential")
TARGET_ERROR = 0.05


def main(out: str, summaries: list[str]) -> None:
    cells = [
        c
        for s in summaries
        for c in json.loads(Path(s).read_text())["cells"]
        if abs(c["model_error"] - TARGET_ERROR) < 1e-12 and c["plant_friction"] == "published"
    ]
    arms = sorted({c["robot"] for c in cells}, key=lambda a: (a != "paper5", a))
    fig, axes = plt.subplots(3, len(arms), figsize=(4.8 * len(arms), 8.4), squeeze=False,
                             constrained_layout=True, sharey=True)  # fmt: skip
    width = 0.26
    for col, arm in enumerate(arms):
        for row, (key, target, label) in enumerate(
            (
                ("detection_probability", 0.97, "detection probability (all modes)"),
                ("detection_probability_detectable", 0.97, "detection (detectable modes)"),
                ("isolation_accuracy", 0.95, "isolation (class and joint, isolable)"),
            )
        ):
            ax = axes[row][col]
            for k, dn in enumerate(DECISIONS):
                vals = []
                for rm in MODELS:
                    m = next(
                        (c["metrics"] for c in cells
                         if (c["robot"], c["residual_model"], c["decision"]) == (arm, rm, dn)),
                        None,
                    )  # fmt: skip
                    vals.append(np.nan if not m else m[key])
                ax.bar(np.arange(len(MODELS)) + (k - 1) * width, vals, width, label=dn)
            ax.axhline(target, color="k", ls="--", lw=1)
            ax.set_xticks(np.arange(len(MODELS)), [m.replace("_", "\n") for m in MODELS])
            ax.set_ylim(0.5, 1.02)
            ax.set_ylabel(label)
            ax.set_title(f"{arm}: 5 % error, published friction", fontsize=9)
            ax.grid(True, axis="y", alpha=0.3)
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, title="decision", loc="outside lower center", ncol=3, fontsize=8)
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2:])
