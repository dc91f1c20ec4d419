"""Figures of the anti-jerk study from the CSVs `cargo xtask report control` writes.

usage: python plot.py DIR   (reads DIR/data/*.csv, writes DIR/*.png)
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

MODES = [("off", "k"), ("shaping", "tab:blue"), ("damping", "tab:red"), ("both", "tab:green")]
CONFIG_COLORS = ["tab:red", "tab:blue", "tab:gray"]


def load(path):
    return np.genfromtxt(path, delimiter=",", names=True, dtype=None, encoding="utf-8")


def figure_modes(data, out):
    fig, axes = plt.subplots(3, 2, figsize=(12, 10), sharex=True, constrained_layout=True)
    for col, (event, title) in enumerate([("tipin", "tip-in A, −20 → 80 N·m"), ("tipout", "tip-out A, 80 → −20 N·m")]):
        ax = axes[:, col]
        for mode, color in MODES:
            d = load(data / f"{event}_A_{mode}.csv")
            t = d["t_ms"]
            m = (t >= -20) & (t <= 600)
            ax[0].plot(t[m], d["engine_torque"][m], color=color, lw=1.2, label=mode)
            ax[1].plot(t[m], d["shaft_torque"][m], color=color, lw=1.0, label=mode)
            ax[2].plot(t[m], d["speed_difference_rpm"][m], color=color, lw=1.0, label=mode)
        ax[0].plot(t[m], d["demand"][m], color="0.6", lw=1.0, ls="--", label="demand")
        ax[0].set_title(f"{title}: engine torque [N·m]", loc="left", fontsize=10)
        ax[1].set_title("drive-shaft torque [N·m]", loc="left", fontsize=10)
        ax[2].set_title(r"engine speed minus referred wheel speed, $\omega_e - i\,\omega_w$ [rpm]", loc="left", fontsize=10)
        ax[2].set_xlabel("time after the demand change [ms]")
        for a in ax:
            a.grid(alpha=0.3)
            a.axhline(0.0, color="0.5", lw=0.6)
        ax[0].legend(fontsize=8, ncol=5, loc="best")
    fig.savefig(out, dpi=100)
    plt.close(fig)


def figure_surge(data, out):
    fig, ax = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True, constrained_layout=True)
    for mode, color, label in [("off", "k", "damping off"), ("damping", "tab:red", "damping, default calibration")]:
        d = load(data / f"surge_{mode}.csv")
        t = d["t_ms"]
        m = (t >= -20) & (t <= 1000)
        ax[0].plot(t[m], d["speed_difference_rpm"][m], color=color, lw=1.0, label=label)
        ax[1].plot(t[m], d["shaft_torque"][m], color=color, lw=1.0, label=label)
    ax[0].set_title(r"surge test, demand 80 → 85 N·m: $\omega_e - i\,\omega_w$ [rpm]", loc="left", fontsize=10)
    ax[1].set_title("drive-shaft torque [N·m]", loc="left", fontsize=10)
    ax[1].set_xlabel("time after the demand step [ms]")
    for a in ax:
        a.grid(alpha=0.3)
    ax[0].legend(fontsize=8)
    fig.savefig(out, dpi=100)
    plt.close(fig)


def figure_delay(data, out):
    d = load(data / "delay_sweep.csv")
    fig, ax = plt.subplots(2, 1, figsize=(9, 8), sharex=True, constrained_layout=True)
    for config, color in enumerate(CONFIG_COLORS):
        m = d["config"] == config
        label = d["label"][m][0]
        ax[0].plot(d["total_delay_ms"][m], d["sigma_damping"][m], marker="o", ms=3, color=color, label=f"damping, {label}")
        ax[0].axhline(d["sigma_off"][m][0], color=color, ls=":", lw=1.0, label=f"without damping, {label}")
        if config < 2:
            ax[1].semilogy(d["total_delay_ms"][m], d["q3_nm"][m], marker="o", ms=3, color=color, label=label)
    ax[0].axhline(0.0, color="k", lw=0.8)
    ax[0].set_title("surge decay rate σ [1/s] (below zero: the surge grows)", loc="left", fontsize=10)
    ax[0].legend(fontsize=8)
    ax[1].set_title("tip-in A, damping mode: Q3 [N·m]", loc="left", fontsize=10)
    ax[1].set_xlabel("total loop delay: combustion delay + half a task period + half a step [ms]")
    ax[1].legend(fontsize=8)
    for a in ax:
        a.grid(alpha=0.3, which="both")
    fig.savefig(out, dpi=100)
    plt.close(fig)


def figure_gain(data, out):
    d = load(data / "gain_sweep.csv")
    fig, ax = plt.subplots(figsize=(9, 4.5), constrained_layout=True)
    for delay, color in zip(np.unique(d["delay_ms"]), ["tab:red", "tab:purple"], strict=False):
        m = d["delay_ms"] == delay
        ax.plot(d["gain"][m], d["sigma"][m], marker="o", ms=3, color=color, label=f"combustion delay {delay:.0f} ms")
    ax.axhline(d["sigma_off"][0], color="k", ls=":", lw=1.0, label="without damping")
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xlabel("damping gain $K_d$ [N·m·s/rad]")
    ax.set_ylabel("surge decay rate σ [1/s]")
    ax.set_title("surge test, 10 ms ECU task", loc="left", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.savefig(out, dpi=100)
    plt.close(fig)


def main():
    root = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parent
    data = root / "data"
    figure_modes(data, root / "modes.png")
    figure_surge(data, root / "surge.png")
    figure_delay(data, root / "delay_sweep.png")
    figure_gain(data, root / "gain_sweep.png")


if __name__ == "__main__":
    main()
