"""Sweep the table's stiffness under the impedance-response scenario and plot
the impedance the robot renders at the tool, |Z(f)|, against its target.

    pip install ./python matplotlib      # matplotlib optional: without it, a table
    python python/examples/stiffness_sweep.py [out_dir]

Each run presses the tool on the table (the table where the plan expects it)
while a virtual hand pushes along the normal with a multisine; implab
estimates Z = F/X over 1–30 Hz (``frf.csv`` in every run's folder). The
rendered impedance should stay on its target M s² + B s + K whatever the
table; the impedance the hand meets (``z_hand``) includes the table.
"""

import csv
import sys
from pathlib import Path

import implab

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "scenarios" / "impedance_response.toml"
STIFFNESS_N_M = [2.0e4, 5.0e4, 1.0e5, 2.0e5]


def main(out: Path) -> None:
    overrides = {
        # pressed on the table, the built-in TDC inner loop
        "table.position_m": [0.75, 0.0, 0.10],
        "controller.inner": "tdc",
        "sweep": {
            "seeds": 1,
            "grid": [{"key": "table.stiffness_n_m", "values": STIFFNESS_N_M}],
        },
    }
    s = implab.sweep(SCENARIO, out, overrides, pandas=False)
    print(f"{sum(s.status.values())} runs: {s.status}; summary {s.path}")
    curves = []
    for run_id, k in zip(s.summary["run_id"], s.summary["table.stiffness_n_m"]):
        with open(out / run_id / "frf.csv", newline="") as f:
            rows = list(csv.DictReader(f))
        curves.append((k, [{c: float(v) for c, v in r.items()} for r in rows]))
    for k, rows in curves:
        worst = max(abs(r["mag_err_db"]) for r in rows)
        print(f"k_e = {k:8.0f} N/m: {len(rows)} bins, worst |Z/Z_d| {worst:.2f} dB")
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no figure")
        return
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for k, rows in curves:
        f = [r["f_hz"] for r in rows]
        ax.loglog(f, [r["z_mag_n_m"] for r in rows], "o-", ms=3, label=f"rendered, k_e = {k:.0e} N/m")
    rows = curves[0][1]
    ax.loglog([r["f_hz"] for r in rows], [r["z_d_mag_n_m"] for r in rows], "k--", label="target Z_d")
    ax.set_xlabel("frequency, Hz")
    ax.set_ylabel("|Z|, N/m")
    ax.set_title("rendered impedance against the table's stiffness")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path = out / "rendered_impedance.png"
    fig.savefig(path, dpi=120)
    print(f"wrote {path}")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("out/stiffness_sweep"))
