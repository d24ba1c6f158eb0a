"""Time per step and peak memory against team size and map side, with an
ideal channel, a lossy one (loss 0.2, delay 2 + jitter 2, range 400) and
that channel relaying two hops (large_team.toml's): the scaling table and
plot of docs/performance.md ("Large teams").

    cargo build --release -p coop-cli && cargo build --release -p coop-core --example step_time
    python scripts/scaling.py            # writes docs/figures/scaling.csv and .png
    python scripts/scaling.py lossy      # re-measures one channel, keeping the CSV's other rows
    python scripts/scaling.py --plot     # the plot alone, from the CSV

Each point is one cooperative (planner) variant on one thread, vehicles on
a lattice over the whole region (``vehicles.layout``), for 100 to 2000
steps (fewer for larger teams). The time per step is the step loop's wall
time over the steps (the best of two runs of the step_time example), so
set-up (the prior map, the windows' first tiles) is left out; the peak
memory is `coop run`'s maximum resident set size for the same steps
(/usr/bin/time). Needs matplotlib for the plot.
"""

import csv
import math
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
COOP = os.environ.get("COOP_BIN", str(ROOT / "target/release/coop"))
STEP_TIME = str(ROOT / "target/release/examples/step_time")
TEAMS = [5, 50, 500, 2000]
SIDES = [200, 1000, 4000, 8000]
def long_steps(n: int) -> int:
    """Enough steps for a steady state and a timing well above the clock's grain."""
    return min(2000, max(100, 40_000 // n))

CHANNELS = {
    "ideal": "period = 5\n",
    "lossy": "period = 5\ndelay = 2\ndelay_jitter = 2\nloss = 0.2\nrange = 400.0\n",
    "relayed": "period = 5\ndelay = 2\ndelay_jitter = 2\nloss = 0.2\nrange = 400.0\nrelay = 2\n",
}
# On a lossy channel every receiver in range learns each batch on its own
# map, so a step costs about N x (vehicles in range) x visits per batch /
# T_c; relaying multiplies that by what each message forwards (everything
# heard within two hops). Points with more vehicles in range than this are
# left out of a series (they take minutes a step or more; the table says so).
MAX_IN_RANGE = {"ideal": math.inf, "lossy": 600, "relayed": 100}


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
    """Milliseconds per step (the step loop alone, the best of two runs of
    the step_time example) and the peak resident set size of `coop run`."""
    best = float("inf")
    for _ in range(2):
        out = subprocess.run(
            [STEP_TIME, path, "cooperative", str(steps)],
            capture_output=True,
            text=True,
            check=True,
            env=dict(os.environ, RAYON_NUM_THREADS="1"),
        )
        best = min(best, float(out.stdout.split()[1]))
    out = subprocess.run(
        ["/usr/bin/time", "-f", "%M", COOP, "run", path, "--threads", "1", "--steps", str(steps)],
        capture_output=True,
        text=True,
        check=True,
    )
    return best, int(out.stderr.strip().splitlines()[-1]) * 1024


def main() -> None:
    out = ROOT / "docs/figures/scaling.csv"
    if sys.argv[1:] == ["--plot"]:
        with open(out) as f:
            plot([dict(r, side=int(r["side"]), vehicles=int(r["vehicles"]), ms_per_step=float(r["ms_per_step"]),
                       peak_mb=float(r["peak_mb"])) for r in csv.DictReader(f)])
        return
    only = sys.argv[1:] or list(CHANNELS)
    rows = []
    if sys.argv[1:] and out.exists():
        with open(out) as f:
            for r in csv.DictReader(f):
                if r["channel"] not in only:
                    rows.append(
                        dict(r, side=int(r["side"]), vehicles=int(r["vehicles"]), steps=int(r["steps"]),
                             ms_per_step=float(r["ms_per_step"]), peak_mb=float(r["peak_mb"]))
                    )
    with tempfile.TemporaryDirectory() as tmp:
        for channel in only:
            for side in SIDES:
                for n in TEAMS:
                    in_range = min(n - 1, n * math.pi * 400.0**2 / side**2)
                    if in_range > MAX_IN_RANGE[channel]:
                        print(f"{channel:7} side {side:5} N {n:5}: left out ({in_range:.0f} in range)", flush=True)
                        continue
                    p = os.path.join(tmp, "s.toml")
                    Path(p).write_text(scenario(n, side, channel))
                    long = long_steps(n)
                    ms, mem = measure(p, long)
                    rows.append(
                        dict(
                            channel=channel,
                            side=side,
                            vehicles=n,
                            steps=long,
                            ms_per_step=ms,
                            peak_mb=round(mem / 1e6, 1),
                        )
                    )
                    print(f"{channel:7} side {side:5} N {n:5}: {ms:8.3f} ms/step, {mem / 1e6:8.0f} MB", flush=True)
    order = list(CHANNELS)
    rows.sort(key=lambda r: (order.index(r["channel"]), r["side"], r["vehicles"]))
    with open(out, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    plot(rows)


def plot(rows) -> None:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib missing: wrote the CSV only", file=sys.stderr)
        return
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.4))
    colours = dict(zip(SIDES, ["tab:blue", "tab:orange", "tab:green", "tab:red"]))
    styles = {"ideal": "-", "lossy": "--", "relayed": ":"}
    for channel, style in styles.items():
        for side in SIDES:
            pts = [r for r in rows if r["channel"] == channel and r["side"] == side]
            if not pts:
                continue
            xs = [r["vehicles"] for r in pts]
            kw = dict(color=colours[side], linestyle=style, marker="o", markersize=4)
            axes[0].loglog(xs, [max(r["ms_per_step"], 1e-3) for r in pts], label=f"{channel}, {side}²", **kw)
            axes[1].loglog(xs, [r["peak_mb"] for r in pts], **kw)
    n = [5, 2000]
    axes[0].loglog(n, [0.002 * x for x in n], color="grey", linewidth=0.8, label="slope 1 (∝ N)")
    axes[0].loglog(n, [0.00001 * x * x for x in n], color="black", linewidth=0.8, label="slope 2 (∝ N²)")
    axes[0].set_ylabel("time per step (ms, one thread)")
    axes[1].set_ylabel("peak memory (MB)")
    for a in axes:
        a.set_xlabel("vehicles N")
        a.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=6.5, ncol=3)
    fig.suptitle(
        "One cooperative variant. Colour: map side; solid: ideal channel; dashed: loss 0.2, "
        "delay 2 + jitter 2, range 400; dotted: the same relaying 2 hops",
        fontsize=8.5,
    )
    fig.tight_layout()
    fig.savefig(ROOT / "docs/figures/scaling.png", dpi=120)
    print("wrote docs/figures/scaling.csv and docs/figures/scaling.png")


if __name__ == "__main__":
    main()
