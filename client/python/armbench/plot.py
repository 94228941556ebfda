"""armbench.plot(runs): the CLI's run figures (client/figures/plots.h) drawn with matplotlib
(Debian's python3-matplotlib), each law in the CLI's colour and dash (palette.json, generated at
build time from sim/palette.h, the one palette table).

    figures = armbench.plot(client.compare(["proposed", "song_huang"], preset="paper-arm3"))
    figures["tracking_error"].savefig("e.png")

The figures, by the CLI's stems: joint_positions (q over the reference q_d, per joint),
tracking_error (e per joint), control_input (u per joint), actuator_output (u_a per joint),
error_norm (‖e‖, log scale), actuator_effectiveness (ρ per actuator), adaptive_states (the
scalar signals the runs' controllers declare, one panel each) and one figure per per-joint
signal a controller declares (s).
"""
import ast
import json
import os

import numpy as np

from armbench.v1 import armbench_pb2 as pb

_PALETTE_FILE = os.path.join(os.path.dirname(__file__), "palette.json")
_palette = None


def palette():
    """The CLI's palette: {"laws": {law: {"color", "dash"}}, "variant_dashes": [...],
    "unknown": {...}, "reference": {...}} (dash: gnuplot's "solid" or "(on,off,…)")."""
    global _palette
    if _palette is None:
        with open(_PALETTE_FILE, encoding="utf-8") as f:
            _palette = json.load(f)
    return _palette


def style_of(law, variant=0):
    """matplotlib line keywords for the `variant`-th run (0: the first) of `law` in a figure,
    as the CLI's StyleOf: the law's colour, its dash, another dash for each further variant."""
    p = palette()
    style = p["laws"].get(law, p["unknown"])
    dash = style["dash"] if variant == 0 else p["variant_dashes"][(variant - 1) %
                                                                 len(p["variant_dashes"])]
    return {"color": style["color"], "linestyle": _linestyle(dash)}


def _linestyle(dash):
    # gnuplot's on/off lengths are in line widths, as matplotlib's (lines.scale_dashes).
    return "solid" if dash == "solid" else (0, tuple(ast.literal_eval(dash)))


def _runs(runs):
    """[(label, Run)] of a Run, a list of Runs or {label: Run} (compare's result)."""
    if isinstance(runs, dict):
        return list(runs.items())
    if hasattr(runs, "signals"):
        return [(runs.label or runs.run_id, runs)]
    return [(run.label or run.run_id, run) for run in runs]


def _law(run):
    """The run's controller by registry name (a Control run's: none, drawn grey)."""
    controller = run.header.scenario.controller
    kind = controller.WhichOneof("params")
    return kind or ""


def _label(name, unit):
    return f"{name} [{unit}]" if unit else name


def plot(runs, window=None):
    """The figures of `runs` (see the module doc) as {stem: matplotlib Figure}; `window`
    (t0, t1) [s] draws that time span alone, as the CLI's --window."""
    try:
        import matplotlib.pyplot as plt
    except ImportError:
        raise ImportError("armbench.plot needs matplotlib (Debian: python3-matplotlib)") from None
    runs = _runs(runs)
    if not runs:
        raise ValueError("plot: no runs")
    seen = {}
    styled = []
    for label, run in runs:
        law = _law(run)
        styled.append((label, run, style_of(law, seen.get(law, 0))))
        seen[law] = seen.get(law, 0) + 1
    m = max(run.dof for _, run, _ in styled)
    units = {}
    for _, run, _ in styled:
        for signal in run.header.signals:
            units.setdefault(signal.name, signal.unit)

    def window_of(run):
        t = run.signals["t"][:, 0]
        if window is None:
            return t, slice(None)
        keep = (t >= window[0]) & (t <= window[1])
        return t[keep], keep

    figures = {}

    def figure(stem, title, panels):
        fig, axes = plt.subplots(len(panels), 1, sharex=True, squeeze=False,
                                 figsize=(7.16, 1.3 * len(panels) + 1.2))
        fig.suptitle(title, fontsize=9)
        figures[stem] = fig
        return fig, axes[:, 0]

    def joint_figure(stem, title, signal, symbol, reference=None):
        if not any(signal in run.signals for _, run, _ in styled):
            return
        fig, axes = figure(stem, title, range(m))
        for i, ax in enumerate(axes):
            for label, run, style in styled:
                if signal not in run.signals or run.signals[signal].shape[1] <= i:
                    continue
                t, keep = window_of(run)
                ax.plot(t, run.signals[signal][keep, i], label=label, linewidth=1, **style)
            if reference is not None:
                _, run, _ = styled[0]
                if reference in run.signals:
                    ref = palette()["reference"]
                    t, keep = window_of(run)
                    ax.plot(t, run.signals[reference][keep, i], color=ref["color"],
                            linestyle=_linestyle(ref["dash"]), linewidth=0.7,
                            label=f"{symbol}_d" if i == 0 else None)
            ax.set_ylabel(_label(f"{symbol}{i + 1}", units.get(signal, "")), fontsize=8)
        _finish(fig, axes)

    joint_figure("joint_positions", "joint positions q and reference q_d per joint", "q", "q",
                 reference="q_ref")
    joint_figure("tracking_error", "tracking error e = q − q_d per joint", "e", "e")
    joint_figure("control_input", "control input u per joint", "u", "u")
    joint_figure("actuator_output", "applied input u_a per joint", "u_a", "u_a")
    fig, axes = figure("error_norm", "tracking error norm ‖e‖ (log scale)", [0])
    for label, run, style in styled:
        t, keep = window_of(run)
        axes[0].semilogy(t, np.linalg.norm(run.signals["e"][keep], axis=1), label=label,
                         linewidth=1, **style)
    axes[0].set_ylabel(_label("‖e‖", units.get("e", "")), fontsize=8)
    _finish(fig, axes)
    joint_figure("actuator_effectiveness", "actuator effectiveness ρ_i(t) per actuator", "rho",
                 "ρ")
    # The controllers' own signals, by their declarations in the run headers.
    declared = {}
    for _, run, _ in styled:
        for signal in run.header.signals:
            if signal.source == pb.SIGNAL_SOURCE_CONTROLLER:
                declared.setdefault(signal.name, signal)
    scalars = [s for s in declared.values() if s.shape != pb.SIGNAL_SHAPE_PER_JOINT]
    if scalars:
        fig, axes = figure("adaptive_states", "controller signals", scalars)
        for ax, signal in zip(axes, scalars):
            for label, run, style in styled:
                if signal.name in run.signals:
                    t, keep = window_of(run)
                    ax.plot(t, run.signals[signal.name][keep, 0], label=label, linewidth=1,
                            **style)
            ax.set_ylabel(_label(signal.name, signal.unit), fontsize=8)
        _finish(fig, axes)
    for signal in declared.values():
        if signal.shape == pb.SIGNAL_SHAPE_PER_JOINT:
            joint_figure(signal.name, f"controller signal {signal.name} per joint", signal.name,
                         signal.name)
    return figures


def _finish(fig, axes):
    axes[-1].set_xlabel("t [s]", fontsize=8)
    for ax in axes:
        ax.tick_params(labelsize=7)
        ax.grid(True, linewidth=0.3, alpha=0.5)
    handles, labels = axes[0].get_legend_handles_labels()
    if handles:
        fig.legend(handles, labels, loc="upper center", ncol=min(len(handles), 4), fontsize=7,
                   bbox_to_anchor=(0.5, 0.95), frameon=False)
    fig.tight_layout(rect=(0, 0, 1, 0.9))
