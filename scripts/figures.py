#!/usr/bin/env python3
"""Figures of a jamflow study, in the layout of Hatano's paper (figures 1-5).

    python3 scripts/figures.py STUDY_DIR

Reads only what `jamflow study` wrote, through the jamflow package's readers (jamflow.Study, jamflow.files):
STUDY_DIR/summary.csv, STUDY_DIR/exponents.json and the per-point files (vacf.csv, msd.csv, hr.csv,
snapshot_*.png) in the point directories named by summary.csv's `dir` column.
Writes STUDY_DIR/figures/fig1..fig5 as .png and .pdf. No physics is computed here: every fitted line, scale
(tau, xi) and exponent comes from the C++ analysis; missing inputs give a panel with a note instead.
"""
import glob
import math
import os
import sys

# The jamflow package's readers (python/jamflow: Run, Study, read_csv): an installed package, else the source
# tree's (its file readers need no compiled part).
try:
    import jamflow.files
except ImportError:
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir, "python"))
    import jamflow.files

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402,F401

try:
    import matplotlib.image as mpimg  # noqa: E402
except ImportError:  # pragma: no cover
    mpimg = None

RATE = r"$\dot\gamma$"


def num(v):
    try:
        x = float(v)
    except (TypeError, ValueError):
        return math.nan
    return x


def finite(x):
    return x is not None and isinstance(x, float) and math.isfinite(x)


def read_summary(study):
    """summary.csv (jamflow.Study) as a list of {column: value} rows."""
    table = jamflow.Study(study).table
    return [{k: (str(row[k]) if k == "dir" else float(row[k])) for k in table.dtype.names} for row in table]


def read_table(path):
    """A point's CSV file (jamflow.files.read_csv) as {column: list}; None when missing or empty."""
    if not os.path.exists(path):
        return None
    t = jamflow.files.read_csv(path)
    if len(t) == 0:
        return None
    return {n: [float(v) for v in t[n]] for n in t.dtype.names}


def rate_label(r):
    e = int(math.floor(math.log10(r) + 1e-9))
    m = r / 10**e
    if abs(m - 1) < 1e-6:
        return r"$10^{%d}$" % e
    return r"$%.3g\times10^{%d}$" % (m, e)


def note(ax, text):
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, fontsize=8, wrap=True,
            color="0.35")


def exponent(ex, key):
    e = ex.get(key) or {}
    v = e.get("value")
    return e if isinstance(v, (int, float)) else None


def fit_line(ax, ex, key, xs, style="-", color="k", label_fmt=None):
    """Draws y = amplitude * x^slope over the fit range (or the data range) from exponents.json."""
    e = exponent(ex, key)
    if not e or not isinstance(e.get("amplitude"), (int, float)) or not isinstance(e.get("slope"), (int, float)):
        return
    lo, hi = (e["fit_range"] if e.get("fit_range") else (min(xs), max(xs)))
    n = 50
    x = [lo * (hi / lo) ** (i / (n - 1)) for i in range(n)] if lo > 0 and hi > lo else [lo, hi]
    y = [e["amplitude"] * xi ** e["slope"] for xi in x]
    err = e.get("err")
    label = label_fmt(e["value"], err) if label_fmt else None
    ax.plot(x, y, style, color=color, lw=1.0, label=label, zorder=1)


def pm(v, e, digits=2):
    if isinstance(e, (int, float)) and math.isfinite(e):
        return rf"{v:.{digits}f}\pm{e:.{digits}f}"
    return f"{v:.{digits}f}"


def main_rows(rows, ex):
    """Rows of the main size and its first seed, rate descending."""
    main_n = (ex.get("study") or {}).get("main_size")
    sizes = sorted({r["N"] for r in rows})
    if main_n is None or float(main_n) not in sizes:
        main_n = max(sizes) if sizes else None
    sel = [r for r in rows if r["N"] == float(main_n)] if main_n is not None else []
    seeds = sorted({r["seed"] for r in sel})
    sel = [r for r in sel if seeds and r["seed"] == seeds[0]]
    return sorted(sel, key=lambda r: -r["rate"]), main_n


def colors(n):
    cmap = plt.get_cmap("viridis")
    return [cmap(0.9 * i / max(1, n - 1)) for i in range(n)]


def scale_of(r, key):
    for k in (key + "_collapse", key):
        if finite(r.get(k)) and r[k] > 0:
            return r[k], k
    return None, None


def scale_inset(ax, rows, main_n, ex, key, base, ylabel, sign):
    """Inset: the seed-averaged scale (the quantity the exponent was fitted to) vs rate, with the fitted line."""
    q = (ex.get(key) or {}).get("quantity") or base
    pts = seed_mean(rows, float(main_n), q) if main_n is not None else []
    if not pts:
        pts = seed_mean(rows, float(main_n), base) if main_n is not None else []
    if not pts:
        return
    ins = ax.inset_axes([0.62, 0.58, 0.35, 0.37])
    x, y, e = zip(*pts)
    ins.errorbar(x, y, yerr=e, fmt="o", ms=3, color="C0")
    fit_line(ins, ex, key, x, label_fmt=lambda v, er: r"$\dot\gamma^{%s%s}$" % (sign, pm(v, er)))
    ins.set_xscale("log")
    ins.set_yscale("log")
    ins.set_xlabel(RATE, fontsize=7, labelpad=1)
    ins.set_ylabel(ylabel, fontsize=7, labelpad=1)
    ins.tick_params(which="both", labelsize=6)
    ins.yaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    if ins.get_legend_handles_labels()[0]:
        ins.legend(fontsize=6, frameon=False)


def save(fig, outdir, name):
    fig.savefig(os.path.join(outdir, name + ".png"), dpi=150)
    fig.savefig(os.path.join(outdir, name + ".pdf"))
    plt.close(fig)


def loglog_quantity(ax, rows, q, ex, key, ylabel, label_fmt):
    pts = [(r["rate"], r[q], r.get(q + "_err", math.nan)) for r in rows if finite(r.get(q)) and r[q] > 0]
    if not pts:
        note(ax, f"no {q} values in summary.csv\n(the on-the-fly dynamics module\nwrites tau, D, l_c, xi)" if q not in ("S", "P", "T") else f"no {q} values in summary.csv")
        ax.set_xlabel(RATE)
        ax.set_ylabel(ylabel)
        return
    x, y, e = zip(*pts)
    e = [v if finite(v) else 0.0 for v in e]
    ax.errorbar(x, y, yerr=e, fmt="o", ms=4, color="C0", zorder=2)
    fit_line(ax, ex, key, x, label_fmt=label_fmt)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(RATE)
    ax.set_ylabel(ylabel)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, frameon=False)


def fig1(study, rows, ex, outdir):
    sel, main_n = main_rows(rows, ex)
    fig, axs = plt.subplots(2, 2, figsize=(9, 7.5))
    cs = colors(len(sel))
    # (a) C_V(t/tau)
    ax = axs[0, 0]
    drawn = 0
    for r, c in zip(sel, cs):
        tau, _ = scale_of(r, "tau")
        t = read_table(os.path.join(study, r["dir"], "vacf.csv"))
        if tau is None or t is None or "C_V" not in t:
            continue
        xs = [ti / tau for ti, ci in zip(t["t"], t["C_V"]) if ti > 0 and finite(ci)]
        ys = [ci for ti, ci in zip(t["t"], t["C_V"]) if ti > 0 and finite(ci)]
        ax.plot(xs, ys, "-", color=c, lw=1.2, label=rate_label(r["rate"]))
        drawn += 1
    ax.set_xscale("log")
    ax.set_xlabel(r"$t/\tau$")
    ax.set_ylabel(r"$C_V(t)$")
    ax.set_title(f"(a) N = {int(main_n) if main_n else '?'}", fontsize=9, loc="left")
    if drawn:
        ax.axhline(0, color="0.7", lw=0.5)
        ax.legend(fontsize=7, frameon=False, title=RATE, title_fontsize=7, loc="lower left")
        scale_inset(ax, rows, main_n, ex, "beta", "tau", r"$\tau$", "-")
    else:
        ax.set_xscale("linear")
        note(ax, "no C_V data yet\n(vacf.csv and tau come from\nthe on-the-fly dynamics module)")
    # (b) MSD/(T tau^2) vs t/tau
    ax = axs[0, 1]
    drawn = 0
    ends = []
    for r, c in zip(sel, cs):
        tau, _ = scale_of(r, "tau")
        t = read_table(os.path.join(study, r["dir"], "msd.csv"))
        if tau is None or t is None or "msd" not in t or not finite(r.get("T")):
            continue
        pts = [(ti / tau, mi / (r["T"] * tau * tau)) for ti, mi in zip(t["t"], t["msd"]) if ti > 0 and finite(mi) and mi > 0]
        if not pts:
            continue
        xs, ys = zip(*pts)
        ax.plot(xs, ys, "-", color=c, lw=1.2, label=rate_label(r["rate"]))
        ends.append(ys[-1] / xs[-1])
        drawn += 1
    ax.set_xlabel(r"$t/\tau$")
    ax.set_ylabel(r"$\langle\delta\mathbf{r}_i^2(t)\rangle/(T\tau^2)$")
    ax.set_title("(b)", fontsize=9, loc="left")
    if drawn:
        ax.set_xscale("log")
        ax.set_yscale("log")
        xl, yl = ax.get_xlim(), ax.get_ylim()
        c = min(ends) if ends else 1.0  # a line proportional to t through the long-time end of the data
        ax.plot([xl[0], xl[1]], [c * xl[0], c * xl[1]], "k--", lw=0.8, label=r"$\propto t$")
        ax.set_xlim(xl)
        ax.set_ylim(yl)
        ax.legend(fontsize=7, frameon=False, title=RATE, title_fontsize=7)
    else:
        note(ax, "no MSD data yet\n(msd.csv and tau come from\nthe on-the-fly dynamics module)")
    # (c) T vs rate
    loglog_quantity(axs[1, 0], sel, "T", ex, "y_T", r"$T$", lambda v, e: r"$\dot\gamma^{%s}$" % pm(v, e))
    axs[1, 0].set_title("(c)", fontsize=9, loc="left")
    # (d) D vs rate
    q = "D_y" if not any(finite(r.get("D")) for r in sel) and any(finite(r.get("D_y")) for r in sel) else "D"
    loglog_quantity(axs[1, 1], sel, q, ex, "y_D", r"$D$" if q == "D" else r"$D_y$",
                    lambda v, e: r"$\dot\gamma^{%s}$" % pm(v, e))
    axs[1, 1].set_title("(d)", fontsize=9, loc="left")
    fig.tight_layout()
    save(fig, outdir, "fig1")


def snapshot_image(pdir):
    """The m_i picture of a point: the dynamics module's last snapshot, else any snapshot-like PNG."""
    for pattern in ("snapshot_last.png", "snapshot*.png", "m_i*.png", "mi*.png"):
        found = sorted(glob.glob(os.path.join(pdir, pattern)))
        if found:
            return found[-1]
    return None


def fig2(study, rows, ex, outdir):
    sel, main_n = main_rows(rows, ex)
    fig, axs = plt.subplots(1, 2, figsize=(9, 4.6))
    picks = [sel[0], sel[-1]] if len(sel) >= 2 else sel[:1]
    for k, ax in enumerate(axs):
        ax.set_xticks([])
        ax.set_yticks([])
        if k >= len(picks):
            note(ax, "only one rate in the study")
            continue
        r = picks[k]
        ax.set_title(f"({'ab'[k]}) {RATE} = {rate_label(r['rate'])}", fontsize=9, loc="left")
        img = snapshot_image(os.path.join(study, r["dir"]))
        if img and mpimg is not None:
            try:
                ax.imshow(mpimg.imread(img))
                ax.set_xlabel(r"$x$ (flow)  —  bright: $m_i < e^{-1}$", fontsize=8)
                ax.set_ylabel(r"$y$ (gradient)", fontsize=8)
                continue
            except Exception as err:  # unreadable image: placeholder
                note(ax, f"cannot read {os.path.basename(img)}: {err}")
                continue
        note(ax, "no m_i snapshot yet\n(snapshot_*.png from the on-the-fly dynamics module)")
    fig.suptitle(r"$m_i=\exp[-\mathbf{p}_i^2/\langle\mathbf{p}_i^2\rangle]$" + (f", N = {int(main_n)}" if main_n else ""),
                 fontsize=10)
    fig.tight_layout()
    save(fig, outdir, "fig2")


def fig3(study, rows, ex, outdir):
    """The tail of H(r) beyond the packing's shells (r >= 2) on the scale of its OZ fit: r (H(r) - c0) / A against
    r / xi (c0 the fit's finite-N offset) collapses onto exp(-r/xi) when the tail is Ornstein-Zernike; inset: xi
    (real space) and xi_k (S_m(k))."""
    sel, main_n = main_rows(rows, ex)
    fig, ax = plt.subplots(figsize=(5.5, 4.5))
    cs = colors(len(sel))
    drawn = 0
    for r, c in zip(sel, cs):
        xi, amp, off = r.get("xi"), r.get("xi_amp"), r.get("xi_offset")
        off = off if finite(off) else 0.0  # the fit is of H - c0 (finite-N offset, docs/analysis.md)
        t = read_table(os.path.join(study, r["dir"], "hr.csv"))
        if not (finite(xi) and finite(amp) and xi > 0 and amp > 0) or t is None or "H" not in t:
            continue
        cnt = t.get("pair_count") or [1.0] * len(t["r"])
        # shells of 0.5 from r = 2, as the fit sees them
        shells = {}
        for ri, hi, ci in zip(t["r"], t["H"], cnt):
            if ri >= 2.0 and ci > 0 and finite(hi):
                k = int((ri - 2.0) / 0.5)
                n, d = shells.get(k, (0.0, 0.0))
                shells[k] = (n + (hi - off) * ci, d + ci)
        pts = [(2.0 + (k + 0.5) * 0.5, n / d) for k, (n, d) in sorted(shells.items()) if d > 0]
        pts = [(x, y) for x, y in pts if y > 0 and x <= 6 * xi + 2]
        if not pts:
            continue
        ax.plot([x / xi for x, _ in pts], [x * y / amp for x, y in pts], "o-", ms=2.5, color=c, lw=1.0,
                label=rate_label(r["rate"]))
        drawn += 1
    ax.set_xlabel(r"$r/\xi$")
    ax.set_ylabel(r"$r\,(H(r) - c_0)/A$  ($r \geq 2$)")
    if drawn:
        xs = [0.0, 8.0]
        ax.plot(xs, [math.exp(-x) for x in xs], "k--", lw=0.8, label=r"$e^{-r/\xi}$")
        ax.set_yscale("log")
        ax.set_ylim(1e-4, 2)
        ax.legend(fontsize=7, frameon=False, title=RATE, title_fontsize=7, loc="lower left")
        ins = ax.inset_axes([0.62, 0.58, 0.35, 0.37])
        for key, quantity, marker, label in (("alpha", "xi", "o", r"$\xi$ (H)"), ("alpha_k", "xi_k", "s", r"$\xi_k$")):
            pts = seed_mean(rows, float(main_n), quantity) if main_n is not None else []
            if not pts:
                continue
            x, y, e = zip(*pts)
            ins.errorbar(x, y, yerr=e, fmt=marker, ms=3, label=label)
            fit_line(ins, ex, key, x, label_fmt=lambda v, er: r"$\dot\gamma^{-%s}$" % pm(v, er))
        ins.set_xscale("log")
        ins.set_yscale("log")
        ins.set_xlabel(RATE, fontsize=7, labelpad=1)
        ins.tick_params(which="both", labelsize=6)
        ins.yaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        if ins.get_legend_handles_labels()[0]:
            ins.legend(fontsize=5, frameon=False)
    else:
        note(ax, "no H(r) tail yet\n(hr.csv, xi and xi_amp come from\nthe on-the-fly dynamics module)")
    ax.set_title(f"N = {int(main_n)}" if main_n else "", fontsize=9, loc="left")
    fig.tight_layout()
    save(fig, outdir, "fig3")


def seed_mean(rows, n, q):
    """Per-rate mean over seeds of quantity q at size n (display only: the analysis does its own averaging)."""
    by = {}
    for r in rows:
        if r["N"] == n and finite(r.get(q)):
            by.setdefault(r["rate"], []).append((r[q], r.get(q + "_err", math.nan)))
    out = []
    for rate in sorted(by):
        vals = by[rate]
        m = sum(v for v, _ in vals) / len(vals)
        errs = [e for _, e in vals if finite(e)]
        e = math.sqrt(sum(x * x for x in errs)) / len(vals) if errs else 0.0
        out.append((rate, m, e))
    return out


def fig4(study, rows, ex, outdir):
    sel, main_n = main_rows(rows, ex)
    main_rows_all = [r for r in rows if main_n is not None and r["N"] == float(main_n)]
    fig, axs = plt.subplots(2, 2, figsize=(9, 7.5))
    for ax, q, key, lab, tag in ((axs[0, 0], "S", "inv_delta_S", r"$S$", "(a)"),
                                 (axs[0, 1], "P", "inv_delta_P", r"$P$", "(b)")):
        pts = seed_mean(main_rows_all, float(main_n), q) if main_n else []
        if not pts:
            note(ax, f"no {q} data")
        else:
            x, y, e = zip(*pts)
            ax.errorbar(x, y, yerr=e, fmt="o", ms=4, color="C0", label=f"N = {int(main_n)}")
            fit_line(ax, ex, key, x, label_fmt=lambda v, er: r"$\dot\gamma^{%s}$" % pm(v, er))
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.legend(fontsize=7, frameon=False)
        ax.set_xlabel(RATE)
        ax.set_ylabel(lab)
        ax.set_title(tag, fontsize=9, loc="left")
    sizes = sorted({r["N"] for r in rows})
    cs = colors(len(sizes))
    for ax, q, key, lab, tag in ((axs[1, 0], "S", "inv_delta_S", r"$S$", "(c)"),
                                 (axs[1, 1], "P", "inv_delta_P", r"$P$", "(d)")):
        drawn = False
        allx = []
        for n, c in zip(sizes, cs):
            pts = seed_mean(rows, n, q)
            if not pts:
                continue
            x, y, e = zip(*pts)
            allx += list(x)
            L = next((r["L"] for r in rows if r["N"] == n and finite(r.get("L"))), math.nan)
            ax.errorbar(x, y, yerr=e, fmt="o-", ms=3.5, lw=0.8, color=c, label=f"L = {L:.3g} (N = {int(n)})")
            drawn = True
        if drawn:
            fit_line(ax, ex, key, allx, style="--", label_fmt=lambda v, er: r"$\propto\dot\gamma^{%.2f}$" % v)
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.legend(fontsize=7, frameon=False)
        else:
            note(ax, f"no {q} data")
        ax.set_xlabel(RATE)
        ax.set_ylabel(lab)
        ax.set_title(tag + " system-size dependence", fontsize=9, loc="left")
    fig.tight_layout()
    save(fig, outdir, "fig4")


def fig5(study, rows, ex, outdir):
    fig, axs = plt.subplots(1, 2, figsize=(9, 4.2))
    b = exponent(ex, "inv_y_rate")
    sizes = sorted({r["N"] for r in rows})
    cs = colors(len(sizes))
    for ax, q, key, sym, tag in ((axs[0], "S", "inv_y_S", "S", "(a)"), (axs[1], "P", "inv_y_P", "P", "(b)")):
        a = exponent(ex, key)
        ax.set_title(tag, fontsize=9, loc="left")
        if not a or not b:
            method = ((ex.get(key) or {}).get("method") or "no finite-size scaling exponents")
            note(ax, "finite-size collapse not available:\n" + method[:160])
            continue
        for n, c in zip(sizes, cs):
            pts = seed_mean(rows, n, q)
            L = next((r["L"] for r in rows if r["N"] == n and finite(r.get("L"))), math.nan)
            if not pts or not finite(L):
                continue
            x = [p[0] * L ** b["value"] for p in pts]
            y = [p[1] * L ** a["value"] for p in pts]
            e = [p[2] * L ** a["value"] for p in pts]
            ax.errorbar(x, y, yerr=e, fmt="o", ms=3.5, color=c, label=f"L = {L:.3g}")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(r"$\dot\gamma L^{1/y_{\dot\gamma}}$")
        ax.set_ylabel(r"$L^{1/y_%s}%s$" % (sym, sym))
        ax.text(0.97, 0.03, r"$1/y_%s = %s$" "\n" r"$1/y_{\dot\gamma} = %s$" % (sym, pm(a["value"], a.get("err")),
                                                                         pm(b["value"], b.get("err"))),
                transform=ax.transAxes, ha="right", va="bottom", fontsize=8)
        ax.legend(fontsize=7, frameon=False, loc="upper left")
        if (ex.get(key) or {}).get("ill_determined"):
            ax.text(0.03, 0.80, "ill-determined\n(no finite-size crossover resolved)", transform=ax.transAxes,
                    va="top", fontsize=7, color="C3")
    fig.tight_layout()
    save(fig, outdir, "fig5")


def main(argv):
    if len(argv) != 2:
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 2
    study = argv[1]
    if not os.path.exists(os.path.join(study, "summary.csv")):
        print(f"figures.py: no summary.csv in {study} (run jamflow study first)", file=sys.stderr)
        return 2
    rows = read_summary(study)
    ex = {}
    try:
        ex = jamflow.Study(study).exponents
    except (OSError, ValueError) as err:
        print(f"figures.py: note: exponents.json unreadable ({err}); fitted lines left out", file=sys.stderr)
    outdir = os.path.join(study, "figures")
    os.makedirs(outdir, exist_ok=True)
    if not rows:
        for name in ("fig1", "fig2", "fig3", "fig4", "fig5"):
            fig, ax = plt.subplots(figsize=(5, 3))
            note(ax, "no finished points in summary.csv")
            save(fig, outdir, name)
        return 0
    for f in (fig1, fig2, fig3, fig4, fig5):
        f(study, rows, ex, outdir)
    print(f"figures.py: wrote {outdir}/fig1..fig5 (.png, .pdf)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
