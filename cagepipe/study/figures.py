"""PNG figures of the formation study (matplotlib, Agg): Fig. 8-11, the comparison, the sweep.

Every function takes finished tables (see `cagepipe.study.tables`) and writes one PNG atomically.
Rates are drawn in percent with their Wilson 95 % intervals.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from cagepipe.files import atomic_path
from cagepipe.shapes.shape import Shape

_DPI = 120


def _figure(figsize: tuple[float, float], rows: int = 1, cols: int = 1, **kw):
    """A pyplot-free figure (no global state) and its axes (a single Axes for 1 × 1)."""
    fig = Figure(figsize=figsize)
    return fig, fig.subplots(rows, cols, **kw)


def _save(fig: Figure, path: str | Path) -> None:
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=_DPI, bbox_inches="tight")


def _finish_bars(
    fig: Figure, ax, sets: list[str], ylabel: str, title: str, ncols: int, path: str | Path
) -> None:
    """Sets along x, rates in percent up to 110, the legend below; save the figure."""
    ax.set_xticks(np.arange(len(sets)), sets)
    ax.set_ylim(0, 110)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(fontsize=7, ncols=ncols, loc="upper center", bbox_to_anchor=(0.5, -0.1))
    _save(fig, path)


def _errors(df: pd.DataFrame, column: str = "rate", interval: str = "ci") -> np.ndarray:
    """Error bars (2, N) in percent of `column` with bounds {interval}_low / {interval}_high."""
    rate = df[column]
    errors = np.vstack([rate - df[f"{interval}_low"], df[f"{interval}_high"] - rate])
    return 100 * np.clip(np.nan_to_num(errors.astype(np.float64)), 0, None)  # no rounding noise


def _has_certified(df: pd.DataFrame) -> bool:
    """Whether a rate table carries the certified rate (`cagepipe.study.certification.rates`)."""
    return "certified_rate" in df.columns


def _certified_bars(ax, x: np.ndarray, df: pd.DataFrame, width: float, **kw) -> None:
    """The certified rate as hatched bars at `x` with their intervals, and the rate with
    undecided verdicts counted as cages as a black tick above each bar."""
    ax.bar(
        x,
        100 * df["certified_rate"].fillna(0),
        width,
        yerr=_errors(df, "certified_rate", "certified_ci"),
        capsize=2,
        hatch="///",
        edgecolor="black",
        linewidth=0.5,
        **kw,
    )
    ax.scatter(x, 100 * df["certified_rate_upper"], marker="_", s=80, color="black", zorder=3)


def basic_rate_figure(basic_rate: pd.DataFrame, path: str | Path) -> None:
    """Fig. 8: rate of the basic design (caged by any formation) per set; with the certified
    columns, the certified rate beside it (hatched; tick: undecided verdicts as cages)."""
    fig, ax = _figure((6, 3.5))
    x = np.arange(len(basic_rate))
    certified = _has_certified(basic_rate)
    width = 0.4 if certified else 0.8
    xp = x - width / 2 if certified else x
    ax.bar(
        xp,
        100 * basic_rate["rate"],
        width,
        yerr=_errors(basic_rate),
        capsize=4,
        color="tab:blue",
        label="plain rule",
    )
    for xi, r in zip(xp, basic_rate["rate"], strict=True):
        ax.text(xi, 100 * r + 1, f"{100 * r:.1f}", ha="center", va="bottom", fontsize=8)
    if certified:
        xc = x + width / 2
        _certified_bars(ax, xc, basic_rate, width, color="tab:cyan", label="certified")
        for xi, r in zip(xc, basic_rate["certified_rate"], strict=True):
            if np.isfinite(r):
                ax.text(xi, 100 * r + 1, f"{100 * r:.1f}", ha="center", va="bottom", fontsize=8)
    ax.axhline(90, color="grey", ls="--", lw=1, label="90 %")
    ax.set_xticks(x, basic_rate["set"])
    ax.set_ylim(0, 105)
    ax.set_ylabel("caged by the basic design (%)")
    title = "Fig. 8: basic design, Wilson 95 % intervals"
    if certified:
        title = "Fig. 8: basic design, plain and certified rate (tick: undecided as cages)"
    ax.set_title(title, fontsize=9 if certified else None)
    if certified:
        ax.legend(fontsize=7, ncols=3, loc="upper center", bbox_to_anchor=(0.5, -0.1))
    else:
        ax.legend(loc="lower right")
    _save(fig, path)


def failures_figure(
    failures: dict[str, list[Shape]], path: str | Path, *, diameter_mm: float
) -> None:
    """Fig. 8 (failures): the shapes of each set caged by no basic formation, in their circle."""
    sets = list(failures)
    cols = max([len(v) for v in failures.values()] + [1])
    fig, axes = _figure((1.6 * cols, 1.7 * len(sets)), len(sets), cols, squeeze=False)
    t = np.linspace(0, 2 * np.pi, 97)
    for row, name in zip(axes, sets, strict=True):
        row[0].set_ylabel(name, fontsize=8)
        for ax in row:
            ax.set_xticks([])
            ax.set_yticks([])
            ax.set_aspect("equal")
            ax.set_xlim(-diameter_mm / 2 - 2, diameter_mm / 2 + 2)
            ax.set_ylim(-diameter_mm / 2 - 2, diameter_mm / 2 + 2)
        for ax in row[max(1, len(failures[name])) :]:
            ax.set_axis_off()
        if not failures[name]:
            row[0].text(0.5, 0.5, "none", ha="center", va="center", transform=row[0].transAxes)
        for ax, shape in zip(row, failures[name], strict=False):
            v = np.vstack([shape.polygon.vertices_mm, shape.polygon.vertices_mm[:1]])
            ax.plot(diameter_mm / 2 * np.cos(t), diameter_mm / 2 * np.sin(t), color="0.7", lw=0.8)
            ax.fill(v[:, 0], v[:, 1], color="tab:orange", alpha=0.8)
            ax.set_title(shape.id, fontsize=6)
    fig.suptitle("Fig. 8: shapes caged by none of the basic formations", fontsize=9)
    _save(fig, path)


_SIZE_LABELS = {
    "enclosing_diameter_mm": "enclosing circle diameter (mm)",
    "area_mm2": "area (mm²)",
    "minimum_width_mm": "minimum width (mm)",
}


def failure_sizes_figure(
    shape_sizes: pd.DataFrame, failure_sizes: pd.DataFrame, path: str | Path
) -> None:
    """Fig. 8 (failure sizes): each size measure of the caged against the uncaged shapes, per
    set (box plots), with the share of each group that is tiny or thin in the legend."""
    sets = list(dict.fromkeys(shape_sizes["set"]))
    fig, axes = _figure((12, 3.8), 1, len(_SIZE_LABELS))
    share = failure_sizes.set_index(["set", "outcome"])["share_tiny_or_thin"]
    x = np.arange(len(sets))
    for ax, (measure, label) in zip(axes, _SIZE_LABELS.items(), strict=True):
        for offset, outcome, colour in ((-0.18, "caged", "tab:blue"), (0.18, "uncaged", "tab:red")):
            data = [
                shape_sizes.loc[
                    (shape_sizes["set"] == s) & (shape_sizes["caged"] == (outcome == "caged")),
                    measure,
                ].to_numpy()
                for s in sets
            ]
            keep = [i for i, d in enumerate(data) if len(d)]
            if not keep:
                continue
            ax.boxplot(
                [data[i] for i in keep],
                positions=x[keep] + offset,
                widths=0.32,
                whis=(5, 95),
                showfliers=False,
                patch_artist=True,
                boxprops={"facecolor": colour, "alpha": 0.5},
                medianprops={"color": "black"},
            )
            ax.plot([], [], color=colour, lw=6, alpha=0.5, label=outcome)
        ax.set_xticks(x, sets, fontsize=8)
        ax.set_ylabel(label)
    notes = [
        f"{s}: uncaged {100 * share[s, 'uncaged']:.0f} %, caged {100 * share[s, 'caged']:.0f} %"
        if (s, "uncaged") in share.index and (s, "caged") in share.index
        else f"{s}: no uncaged shape"
        for s in sets
    ]
    axes[0].legend(fontsize=7)
    fig.suptitle(
        "Fig. 8 (failures): size of uncaged vs caged shapes (boxes: quartiles, whiskers 5-95 %)\n"
        "tiny or thin: " + "; ".join(notes),
        fontsize=9,
    )
    _save(fig, path)


def rows_figure(row_rate: pd.DataFrame, path: str | Path) -> None:
    """Fig. 9-10: rate of each row (fixed h, w free) per set; the best row of a set starred.
    With the certified columns, each row's certified rate as a hatched bar inside its bar."""
    sets = list(dict.fromkeys(row_rate["set"]))
    heights = sorted(row_rate["h_mm"].unique())
    width = 0.8 / len(heights)
    certified = _has_certified(row_rate)
    fig, ax = _figure((7, 3.5))
    for k, h in enumerate(heights):
        d = row_rate[row_rate["h_mm"] == h].set_index("set").loc[sets]
        x = np.arange(len(sets)) + (k - (len(heights) - 1) / 2) * width
        bars = ax.bar(x, 100 * d["rate"], width, yerr=_errors(d), capsize=2, label=f"h = {h:g} mm")
        if certified:
            colour = bars.patches[0].get_facecolor()
            _certified_bars(ax, x, d, width * 0.55, color=colour, alpha=0.6)
        for xi, r, best in zip(x, d["rate"], d["best"], strict=True):
            if best:
                ax.text(xi, 100 * r + 2, "*", ha="center", fontsize=12)
    title = "Fig. 9-10: rate per row (fixed h, any w); * best row"
    if certified:
        ax.bar([np.nan], [np.nan], hatch="///", color="white", edgecolor="black", label="certified")
        title = "Fig. 9-10: rate per row (any w), plain and certified (hatched; tick: undecided)"
    _finish_bars(fig, ax, sets, "caged by the row (%)", title, len(heights) + certified, path)


def formations_figure(formation_rate: pd.DataFrame, path: str | Path) -> None:
    """Fig. 11: rate of each basic formation, a grid of circles (area ∝ rate) per set; with the
    certified columns, a dark inner circle (area ∝ certified rate) and both numbers."""
    basic = formation_rate[formation_rate["kind"] == "basic"]
    sets = list(dict.fromkeys(basic["set"]))
    certified = _has_certified(basic)
    fig, axes = _figure((3.2 * len(sets), 3), 1, len(sets), squeeze=False)
    for ax, name in zip(axes[0], sets, strict=True):
        d = basic[basic["set"] == name]
        ax.scatter(d["w_mm"], d["h_mm"], s=600 * d["rate"], color="tab:green", alpha=0.6)
        if certified:
            ax.scatter(
                d["w_mm"], d["h_mm"], s=600 * d["certified_rate"], color="darkgreen", alpha=0.7
            )
        for r in d.itertuples():
            label = f"{100 * r.rate:.0f}"
            if certified:
                c = r.certified_rate
                label += "\n" + (f"{100 * c:.0f}" if np.isfinite(c) else "–")
            ax.text(r.w_mm, r.h_mm, label, ha="center", va="center", fontsize=6 if certified else 7)
        ax.set_title(name, fontsize=9)
        ax.set_xlabel("w (mm)")
        ax.set_xlim(d["w_mm"].min() - 10, d["w_mm"].max() + 10)
        ax.set_ylim(d["h_mm"].min() - 7, d["h_mm"].max() + 7)
    axes[0, 0].set_ylabel("h (mm)")
    title = "Fig. 11: rate per formation (%)"
    if certified:
        title = (
            "Fig. 11: rate per formation (%), plain (light, upper number) and certified "
            "(dark, lower number; – : too few sampled verdicts)"
        )
    fig.suptitle(title, fontsize=10 if not certified else 9)
    _save(fig, path)


def comparison_figure(comparison: pd.DataFrame, path: str | Path) -> None:
    """Basic design vs simplified design (best row) vs Fig. 1(d) squares, per set."""
    sets = list(dict.fromkeys(comparison["set"]))
    designs = list(dict.fromkeys(comparison["design"]))
    width = 0.8 / len(designs)
    fig, ax = _figure((7, 3.5))
    for k, design in enumerate(designs):
        d = comparison[comparison["design"] == design].set_index("set").reindex(sets)
        x = np.arange(len(sets)) + (k - (len(designs) - 1) / 2) * width
        ax.bar(x, 100 * d["rate"], width, yerr=_errors(d), capsize=2, label=design)
    _finish_bars(fig, ax, sets, "caged (%)", "Designs compared", len(designs), path)


def sweep_heatmap_figure(sweep_rate: pd.DataFrame, path: str | Path) -> None:
    """Fine sweep: rate of each single formation over (w, h), one panel per set."""
    sets = list(dict.fromkeys(sweep_rate["set"]))
    fig, axes = _figure((3.3 * len(sets), 3.2), 1, len(sets), squeeze=False)
    for ax, name in zip(axes[0], sets, strict=True):
        d = sweep_rate[sweep_rate["set"] == name].pivot(index="h_mm", columns="w_mm", values="rate")
        w, h = d.columns.to_numpy(), d.index.to_numpy()
        image = ax.pcolormesh(
            _edges(w), _edges(h), 100 * d.to_numpy(), vmin=0, vmax=100, cmap="viridis"
        )
        ax.set_title(name, fontsize=9)
        ax.set_xlabel("w (mm)")
        ax.set_aspect("equal")
    axes[0, 0].set_ylabel("h (mm)")
    fig.colorbar(image, ax=axes[0].tolist(), label="caged by the formation (%)", shrink=0.8)
    fig.suptitle("Fine sweep: rate per formation", fontsize=10)
    _save(fig, path)


def _edges(centres: np.ndarray) -> np.ndarray:
    step = np.diff(centres).mean() if len(centres) > 1 else 1.0
    return np.r_[centres - step / 2, centres[-1] + step / 2]


def fixed_h_figure(fixed: pd.DataFrame, optimum: pd.DataFrame, path: str | Path) -> None:
    """One-actuator design (fixed h, any w) rate vs h/D per set; 3/8 and footnote 5's range."""
    fig, ax = _figure((6.5, 3.8))
    for name, d in fixed.groupby("set", sort=False):
        d = d.sort_values("h_over_D")
        line = ax.plot(d["h_over_D"], 100 * d["rate"], marker="o", ms=3, label=name)[0]
        ax.fill_between(
            d["h_over_D"], 100 * d["ci_low"], 100 * d["ci_high"], color=line.get_color(), alpha=0.1
        )
        best = optimum[optimum["set"] == name].iloc[0]
        ax.plot(best["best_h_over_D"], 100 * best["best_rate"], "*", color=line.get_color(), ms=10)
    ax.axvspan(0.25, 0.5, color="grey", alpha=0.1, label="D:h from 4:1 to 2:1")
    ax.axvline(3 / 8, color="k", ls=":", lw=1, label="h/D = 3/8")
    ax.set_xlabel("h / D")
    ax.set_ylabel("caged with w free (%)")
    ax.set_title("One-actuator design: rate vs fixed h; * optimum")
    ax.legend(fontsize=7)
    _save(fig, path)


def study_figures(
    tables: str | Path,
    formations_path: str | Path,
    shape_paths: list[str | Path],
    out_dir: str | Path,
    *,
    examples: int,
) -> None:
    """Fig. 8-11 and the comparison from a study's table folder; `examples` failures a set."""
    from cagepipe.shapes.io import read_shape_set
    from cagepipe.study.formations import read_formations
    from cagepipe.study.tables import read_table

    _, _, diameter = read_formations(formations_path)
    out = Path(out_dir)
    basic_rate_figure(read_table(tables, "basic_rate"), out / "fig08_basic_rate.png")
    rows_figure(read_table(tables, "row_rate"), out / "fig09_10_rows.png")
    formations_figure(read_table(tables, "formation_rate"), out / "fig11_formations.png")
    comparison_figure(read_table(tables, "comparison"), out / "comparison.png")
    failures = read_table(tables, "failures")
    chosen = {}
    for path in shape_paths:
        shape_set = read_shape_set(path)
        failed = set(failures.loc[failures["set"] == shape_set.name, "shape_id"])
        chosen[shape_set.name] = [s for s in shape_set.shapes if s.id in failed][:examples]
    failures_figure(chosen, out / "fig08_failures.png", diameter_mm=diameter)
    failure_sizes_figure(
        read_table(tables, "shape_sizes"),
        read_table(tables, "failure_sizes"),
        out / "fig08_failure_sizes.png",
    )


def certified_figures(tables: str | Path, out_dir: str | Path) -> None:
    """Fig. 8 (basic design), Fig. 9-10 (rows) and Fig. 11 (formations) with the plain and the
    certified rate, from the certified tables folder (`cagepipe.study.certification.rates`)."""
    from cagepipe.study.tables import read_table

    out = Path(out_dir)
    basic_rate_figure(read_table(tables, "certified_basic_rate"), out / "fig08_basic_rate.png")
    rows_figure(read_table(tables, "certified_row_rate"), out / "fig09_10_rows.png")
    formations_figure(read_table(tables, "certified_formation_rate"), out / "fig11_formations.png")


def sweep_figures(tables: str | Path, out_dir: str | Path) -> None:
    """The sweep's heat map and fixed-h curve from its table folder."""
    from cagepipe.study.tables import read_table

    out = Path(out_dir)
    sweep_heatmap_figure(read_table(tables, "sweep_rate"), out / "sweep_heatmap.png")
    fixed_h_figure(
        read_table(tables, "sweep_fixed_h"),
        read_table(tables, "sweep_optimum"),
        out / "sweep_fixed_h.png",
    )
