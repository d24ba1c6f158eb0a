"""Time per step and peak memory against team size and map side, with an
ideal channel and with large_team.toml's lossy, delayed, ranged, relaying
one: the scaling table and plot of docs/performance.md ("Large teams").

    cargo build --release -p coop-cli
    python scripts/scaling.py            # writes docs/figures/scaling.csv and .png

Each point is one cooperative (planner) variant on one thread, vehicles on
a lattice over the whole region (``vehicles.layout``). The time per step is
the difference between a run of SHORT and one of LONG steps, divided by
LONG - SHORT, so setup (the prior map, the windows' first tiles) is left
out; the peak memory is the long run's maximum resident set size
(/usr/bin/time). Needs matplotlib for the plot.
"""

import csv
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
COOP = os.environ.get("COOP_BIN", str(ROOT / "target/release/coop"))
TEAMS = [5, 50, 500, 2000]
SIDES = [200, 1000, 4000, 8000]
SHORT, LONG = 20, 120

CHANNELS = {
    "ideal": "period = 5\n",
    "lossy": "period = 5\ndelay = 2\ndelay_jitter = 2\nloss = 0.2\nrange = 400.0\nrelay = 2\n",
}


def scenario(n: int, side: int, channel: str) -> str:
    text = (ROOT / "scenarios/large_team.toml").read_text()
    text = re.sub(r"(?m)^count = .*$", f"count = {n}", text)
    text = re.sub(r"(?m)^width = .*$", f"width = {side}.0", text)
    text = re.sub(r"(?m)^height = .*$", f"height = {side}.0", text)
    text = re.sub(
        r"(?m)^layout = .*$",
        f'layout = {{ kind = "grid", region = [0.0, 0.0, {side}.0, {side}.0], heading_deg = 90.0 }}',
        text,
    )
    head, rest = text.split("[comms]\n", 1)
    rest = rest.split("[record]\n", 1)[1]
    return head + "[comms]\n" + CHANNELS[channel] + "\n[record]\n" + rest


def measure(path: str, steps: int) -> tuple[float, int]:
    out = subprocess.run(
        ["/usr/bin/time", "-f", "%e %M", COOP, "run", path, "--threads", "1", "--steps", str(steps)],
        capture_output=True,
        text=True,
        check=True,
    )
    wall, kb = out.stderr.strip().splitlines()[-1].split()
    return float(wall), int(kb) * 1024


def main() -> None:
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for channel in CHANNELS:
            for side in SIDES:
                for n in TEAMS:
                    p = os.path.join(tmp, "s.toml")
                    Path(p).write_text(scenario(n, side, channel))
                    t0, _ = measure(p, SHORT)
                    t1, mem = measure(p, LONG)
                    per_step = max(t1 - t0, 0.0) / (LONG - SHORT)
                    rows.append(
                        dict(channel=channel, side=side, vehicles=n, ms_per_step=1e3 * per_step, peak_mb=mem / 1e6)
                    )
                    print(f"{channel:5} side {side:5} N {n:5}: {1e3 * per_step:8.2f} ms/step, {mem / 1e6:8.0f} MB", flush=True)
    out = ROOT / "docs/figures/scaling.csv"
    with open(out, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib missing: wrote the CSV only", file=sys.stderr)
        return
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for channel, style in (("ideal", "-"), ("lossy", "--")):
        for side in SIDES:
            pts = [r for r in rows if r["channel"] == channel and r["side"] == side]
            xs = [r["vehicles"] for r in pts]
            axes[0].loglog(xs, [max(r["ms_per_step"], 1e-3) for r in pts], style, marker="o", label=f"{channel}, {side}²")
            axes[1].loglog(xs, [r["peak_mb"] for r in pts], style, marker="o", label=f"{channel}, {side}²")
    axes[0].set_ylabel("time per step (ms, one thread)")
    axes[1].set_ylabel("peak memory (MB)")
    for a in axes:
        a.set_xlabel("vehicles N")
        a.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=7, ncol=2)
    fig.suptitle("coop: one cooperative variant, ideal channel (solid) and large_team's lossy one (dashed)")
    fig.tight_layout()
    fig.savefig(ROOT / "docs/figures/scaling.png", dpi=120)
    print("wrote docs/figures/scaling.csv and docs/figures/scaling.png")


if __name__ == "__main__":
    main()
