"""The benchmark's leaderboard (diagrams/studies/benchmark.py's rows): per case, each
metric's mean over the seeds with its 95 % bootstrap interval and its rank (ties where
intervals overlap, diagrams/studies/ranking.py), the case's Pareto set and the suite's
rule; overall, the rule's score; as OUT/leaderboard.md and a self-contained
OUT/leaderboard.html (sortable tables, the figures embedded), with small multiples per
contour (F_N and e_s of every controller, the steady window shaded) and one Pareto
figure (force error against tangential error, marker size = chattering).

Colours are Okabe & Ito's colour-blind-safe palette, each controller also with its own
line style and marker, so a grey print still tells them apart.
"""

import base64
import html
import io
import math
import textwrap
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from contour_tracking.diagrams.log_schema import read_log
from contour_tracking.diagrams.studies.ranking import (
    METRICS,
    RESAMPLES,
    SETTLED,
    Estimate,
    estimate,
    metric_value,
    pareto_set,
    rank_text,
    tied_ranks,
)

OKABE_ITO = ("#E69F00", "#56B4E9", "#009E73", "#0072B2", "#D55E00", "#CC79A7", "#000000")
LINE_STYLES = ("-", "--", "-.", ":")
MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")
DPI = 80


def style(i: int) -> dict:
    """The i-th controller's colour, line style and marker."""
    return {
        "color": OKABE_ITO[i % len(OKABE_ITO)],
        "linestyle": LINE_STYLES[(i // len(OKABE_ITO) + i) % len(LINE_STYLES)],
        "marker": MARKERS[i % len(MARKERS)],
    }


@dataclass
class CaseResult:
    label: str  # contour-option-…
    options: dict[str, str]  # case and axis → option
    runs: dict[str, list[dict]]  # controller → its rows, one per seed
    estimates: dict[str, dict[str, Estimate]]  # metric → controller → estimate
    ranks: dict[str, dict[str, tuple[int, bool]]]  # metric → controller → (rank, tied)
    scores: dict[str, float]  # controller → the rule's weighted mean rank
    pareto: list[str]  # the controllers no other beats on every ranked metric


def _fmt(value: float, digits: int = 3) -> str:
    return "—" if value is None or math.isinf(value) else f"{value:.{digits}g}"


def _sortable(value):
    """A cell's sort key: a failed (infinite) value after every number."""
    return 1e300 if isinstance(value, float) and math.isinf(value) else value


def estimate_text(e: Estimate) -> str:
    if e.failed:
        return "failed"
    if e.low == e.high:
        return _fmt(e.mean)
    return f"{_fmt(e.mean)} [{_fmt(e.low)}, {_fmt(e.high)}]"


PARETO = "fig_pareto.png"
SIGNALS = {"F_N": "force", "e_s": "e_s"}  # a log's signal → its figures' name


def output_names(suite) -> list[str]:
    """What a benchmark writes beside its runs: the Pareto figure, two small-multiple
    figures per contour (fig_<case>_force.png, fig_<case>_e_s.png), the leaderboards."""
    figures = [f"fig_{case}_{word}.png" for case in suite.cases for word in SIGNALS.values()]
    return [PARETO, *figures, "leaderboard.md", "leaderboard.html"]


class Board:
    def __init__(self, rows: list[dict], suite, controllers: list[str], source, cases, folder_of):
        """rows: the runs'; suite: the BenchmarkSuite; cases: benchmark.case_names(suite);
        folder_of(out, label, controller, seed): a run's folder (benchmark.run_folder)."""
        self.suite, self.controllers, self.source = suite, controllers, source
        self.folder_of = folder_of
        self.weights = suite.ranking or dict.fromkeys(METRICS, 1.0)
        self.ranked = [m for m, w in self.weights.items() if w > 0]
        axes = ["case", *suite.variations]
        by_case: dict[str, dict[str, list[dict]]] = {}
        for row in rows:
            label = "-".join(str(row[a]) for a in axes)
            by_case.setdefault(label, {}).setdefault(row["controller"], []).append(row)
        self.cases = [
            self._judge(label, options, by_case[label])
            for label, options, _ in cases
            if label in by_case
        ]

    def _judge(self, label, options, runs) -> CaseResult:
        estimates = {
            m: {
                c: estimate([metric_value(r, METRICS[m]) for r in runs.get(c, [])])
                for c in self.controllers
            }
            for m in METRICS
        }
        ranks = {m: tied_ranks(estimates[m]) for m in METRICS}
        total = sum(self.weights[m] for m in self.ranked)
        scores = {
            c: sum(self.weights[m] * ranks[m][c][0] for m in self.ranked) / total
            for c in self.controllers
        }
        points = {c: tuple(estimates[m][c].mean for m in self.ranked) for c in self.controllers}
        return CaseResult(label, options, runs, estimates, ranks, scores, pareto_set(points))

    def title(self, options: dict[str, str]) -> str:
        """A case in words: each of its names through the suite's `titles`."""
        return ", ".join(self.suite.titles.get(v, v) for v in options.values())

    def overall(self) -> list[tuple[str, float, dict[str, float], int]]:
        """(controller, score, metric → mean rank, Pareto cases), best score first."""
        out = []
        for c in self.controllers:
            score = float(np.mean([case.scores[c] for case in self.cases]))
            means = {m: float(np.mean([k.ranks[m][c][0] for k in self.cases])) for m in METRICS}
            pareto = sum(c in case.pareto for case in self.cases)
            out.append((c, score, means, pareto))
        return sorted(out, key=lambda o: (o[1], o[0]))

    # -- text ---------------------------------------------------------------------------

    def rule_text(self) -> list[str]:
        windows = sorted({(n, c.steady_from) for n, c in self.suite.cases.items()})
        weights = ", ".join(f"{m} × {w:g}" for m, w in self.weights.items() if w > 0)
        return [
            "- **Window, the same for every controller.** Transient metrics (impact peak, "
            "lift-offs, settling time = end of the first-contact bouncing − first contact) "
            "from first contact; steady metrics (force and tangential error, Γ_τ, effort) "
            "over each case's fixed window, from steady_from to the end of the run: "
            + ", ".join(f"{n} {s:g} s" for n, s in windows)
            + ". A run not settled when its window opens (off the wall in it, or landed "
            "less than 0.2 s before it) is marked so and its steady metrics count as failed.",
            f"- **Seeds.** Every case whose sensor has noise runs {self.suite.seeds} seeds "
            "(sensor.seed = 1 … N); a noiseless case runs once. A cell is the mean over the "
            f"seeds and its 95 % bootstrap interval (scipy.stats.bootstrap, percentile, "
            f"{RESAMPLES} resamples, seeded).",
            "- **Ranks.** Per case and metric, lower is better; a controller whose interval "
            "overlaps that of the best of the group before it shares its rank, written `2=`; "
            "failed ones share the last rank.",
            f"- **Rule.** A case's score is the weighted mean of its metric ranks ({weights}); "
            "the overall score is the mean over the cases, lower is better. A case's Pareto "
            "set: the controllers no other beats on every ranked metric.",
        ]

    def markdown(self, figures: dict[str, str]) -> str:
        lines = [
            "# Contour-tracking benchmark",
            "",
            f"Generated by `contour benchmark {self.source}` (diagrams/studies/benchmark.py, "
            "leaderboard.py); the controllers' gains are the suite's controller file's "
            "(`contour tune`). Each run's folder is runs/<case>/[seed<k>/]<controller>/. "
            f"{len(self.controllers)} controllers × {len(self.cases)} cases.",
            "",
            *self.rule_text(),
            "",
            "## Overall",
            "",
        ]
        lines += self._md_table(*self.overall_table())
        for name, caption in figures.items():
            lines += ["", f"![{caption}]({name})"]
        lines += ["", "## Per case", ""]
        for case in self.cases:
            lines += [
                f"### {self.title(case.options)} (`{case.label}`)",
                "",
                f"Pareto set: {', '.join(case.pareto)}.",
                "",
                *self._md_table(*self.case_table(case)),
                "",
            ]
            for c, runs in case.runs.items():
                failed = [r for r in runs if r["status"] == "failed"]
                if failed:
                    lines += [f"{c} did not run: {failed[0].get('message', '')}", ""]
        return "\n".join(lines)

    @staticmethod
    def _md_table(head: list[str], body: list[list[tuple[str, float | str]]]) -> list[str]:
        return [
            "| " + " | ".join(head) + " |",
            "|" + "---|" * len(head),
            *("| " + " | ".join(text for text, _ in row) + " |" for row in body),
        ]

    def overall_table(self):
        head = ["rank", "controller", "score", "Pareto cases"]
        head += [f"mean rank {METRICS[m].heading}" for m in METRICS]
        body = []
        for place, (c, score, means, pareto) in enumerate(self.overall(), start=1):
            row = [(str(place), place), (c, c), (f"{score:.2f}", score)]
            row.append((f"{pareto}/{len(self.cases)}", pareto))
            row += [(f"{means[m]:.2f}", means[m]) for m in METRICS]
            body.append(row)
        return head, body

    def case_table(self, case: CaseResult):
        head = ["controller", "score", "runs settled"] + [METRICS[m].heading for m in METRICS]
        body = []
        for c in sorted(self.controllers, key=lambda c: (case.scores[c], c)):
            runs = case.runs.get(c, [])
            settled = sum(bool(r.get(SETTLED)) for r in runs)
            mark = " (Pareto)" if c in case.pareto else ""
            row = [(c + mark, c), (f"{case.scores[c]:.2f}", case.scores[c])]
            row.append((f"{settled}/{len(runs)}", settled))
            for m in METRICS:
                e, (rank, tied) = case.estimates[m][c], case.ranks[m][c]
                row.append((f"{estimate_text(e)} ({rank_text(rank, tied)})", e.mean))
            body.append(row)
        return head, body

    def html(self, figures: dict[str, str], images: dict[str, bytes]) -> str:
        def table(head, body):
            cells = "".join(f"<th>{html.escape(h)}</th>" for h in head)
            rows = []
            for row in body:
                tds = "".join(
                    f'<td data-v="{html.escape(str(_sortable(v)))}">{html.escape(text)}</td>'
                    for text, v in row
                )
                rows.append(f"<tr>{tds}</tr>")
            return (
                f'<table class="sortable"><thead><tr>{cells}</tr></thead>'
                f"<tbody>{''.join(rows)}</tbody></table>"
            )

        def image(name):
            data = base64.b64encode(images[name]).decode()
            alt = html.escape(figures[name])
            return (
                f'<figure><img alt="{alt}" src="data:image/png;base64,{data}">'
                f"<figcaption>{alt}</figcaption></figure>"
            )

        parts = [
            "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>",
            "<title>Contour-tracking benchmark</title><style>",
            "body{font-family:sans-serif;margin:1.5em;max-width:110em}"
            "table{border-collapse:collapse;margin:.5em 0}"
            "th,td{border:1px solid #bbb;padding:.2em .5em;font-size:.85em}"
            "th{cursor:pointer;background:#eee}img{max-width:100%}",
            "</style></head><body><h1>Contour-tracking benchmark</h1>",
            f"<p>Generated by <code>contour benchmark {html.escape(self.source)}</code>.</p><ul>",
            *(
                f"<li>{html.escape(t.lstrip('- ').replace('**', ''))}</li>"
                for t in self.rule_text()
            ),
            "</ul><h2>Overall</h2>",
            table(*self.overall_table()),
            *(image(n) for n in figures),
            "<h2>Per case</h2>",
        ]
        for case in self.cases:
            parts += [
                f"<h3>{html.escape(self.title(case.options))} ({html.escape(case.label)})</h3>",
                f"<p>Pareto set: {html.escape(', '.join(case.pareto))}.</p>",
                table(*self.case_table(case)),
            ]
        parts.append(SORT_SCRIPT + "</body></html>")
        return "\n".join(parts) + "\n"

    # -- figures ------------------------------------------------------------------------

    def contours(self) -> dict[str, list[CaseResult]]:
        out: dict[str, list[CaseResult]] = {}
        for case in self.cases:
            out.setdefault(case.options["case"], []).append(case)
        return out

    def _logs(self, out: Path, case: CaseResult, controller: str):
        runs = case.runs.get(controller, [])
        seeds = sorted(str(r.get("seed") or "") for r in runs)
        seed = int(seeds[0]) if seeds and seeds[0] else None
        path = self.folder_of(out, case.label, controller, seed) / "log.npz"
        return read_log(path) if path.is_file() else None

    def small_multiples(self, out: Path, contour: str, cases: list[CaseResult], signal: str):
        """One panel per variation of a contour, every controller's F_N (or e_s) in it."""
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        columns = min(4, len(cases))
        rows = math.ceil(len(cases) / columns)
        figure = Figure(
            figsize=(3.4 * columns + 2.2, 2.5 * rows + 0.8), dpi=DPI, layout="constrained"
        )
        FigureCanvasAgg(figure)
        axes = figure.subplots(rows, columns, sharex=True, squeeze=False).ravel()
        force = signal == "F_N"
        for ax, case in zip(axes, cases, strict=False):
            start = self.suite.cases[case.options["case"]].steady_from
            kept, reference = [], None
            for i, c in enumerate(self.controllers):
                logs = self._logs(out, case, c)
                if logs is None:
                    continue
                s = style(i)
                ax.plot(
                    logs["t"],
                    logs[signal],
                    color=s["color"],
                    linestyle=s["linestyle"],
                    linewidth=1.0,
                    label=c,
                )
                kept.append(logs[signal][logs["t"] >= start])
                reference = logs
            if force and reference is not None:
                ax.plot(
                    reference["t"],
                    reference["F_ref"],
                    color="0.4",
                    linestyle=(0, (1, 1)),
                    linewidth=1.0,
                    label="reference F_ref",
                )
            ax.axvspan(start, ax.get_xlim()[1], color="0.9", zorder=0, label="steady window")
            if kept:
                values = np.concatenate(kept)
                low, high = np.percentile(values, [1, 99])
                pad = 0.25 * (high - low) + (0.5 if force else 1e-4)
                ax.set_ylim(low - pad, high + pad)
            words = [self.suite.titles.get(v, v) for k, v in case.options.items() if k != "case"]
            ax.set_title("\n".join(textwrap.wrap(", ".join(words) or case.label, 40)), fontsize=8)
            ax.grid(True, alpha=0.3)
            ax.tick_params(labelsize=7)
        for ax in axes[len(cases) :]:
            ax.set_visible(False)
        label = (
            "F_N [N], clipped to the steady window's range"
            if force
            else "e_s [m], clipped to the steady window's range"
        )
        figure.supylabel(label, fontsize=9)
        figure.supxlabel("time t [s] (shaded: the case's steady window)", fontsize=9)
        handles, names = axes[0].get_legend_handles_labels()
        figure.legend(handles, names, loc="outside right upper", fontsize=8)
        what = "normal force" if force else "tangential error"
        figure.suptitle(
            f"{self.suite.titles.get(contour, contour)}: {what}, every controller", fontsize=11
        )
        return figure

    def pareto_figure(self):
        """Force error against tangential error, each case × controller (its mean over the
        seeds), one panel per contour; marker size ∝ √Γ_τ, filled when in the case's
        Pareto set. Runs whose steady metrics failed are left out (counted in the title)."""
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        contours = self.contours()
        figure = Figure(figsize=(3.6 * len(contours) + 2.4, 3.8), dpi=DPI, layout="constrained")
        FigureCanvasAgg(figure)
        axes = figure.subplots(1, len(contours), squeeze=False)[0]
        chatter = [
            case.estimates["chattering"][c].mean
            for case in self.cases
            for c in self.controllers
            if not case.estimates["chattering"][c].failed
        ]
        scale = max(chatter) if chatter else 1.0
        for ax, (contour, cases) in zip(axes, contours.items(), strict=True):
            left_out = 0
            for i, c in enumerate(self.controllers):
                s = style(i)
                for k, case in enumerate(cases):
                    f, e = case.estimates["force_rms"][c], case.estimates["e_s_rms"][c]
                    g = case.estimates["chattering"][c]
                    if f.failed or e.failed or g.failed:
                        left_out += 1
                        continue
                    ax.scatter(
                        f.mean,
                        e.mean,
                        s=12 + 200 * math.sqrt(g.mean / scale),
                        marker=s["marker"],
                        edgecolors=s["color"],
                        linewidths=1.2,
                        facecolors=s["color"] if c in case.pareto else "none",
                        alpha=0.85,
                        label=c if k == 0 else None,
                    )
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel("force error RMS [N]", fontsize=9)
            ax.set_title(
                f"{self.suite.titles.get(contour, contour)} ({left_out} not judged)", fontsize=9
            )
            ax.grid(True, alpha=0.3, which="both")
        axes[0].set_ylabel("tangential error e_s RMS [m]", fontsize=9)
        handles, names = [], []
        for ax in axes:
            for h, n in zip(*ax.get_legend_handles_labels(), strict=True):
                if n not in names:
                    handles.append(h)
                    names.append(n)
        figure.legend(handles, names, loc="outside right upper", fontsize=8, markerscale=0.6)
        figure.suptitle(
            "Force against tangential error, one point per case; size ∝ √Γ_τ, "
            "filled: in the case's Pareto set",
            fontsize=10,
        )
        return figure

    def captions(self) -> dict[str, str]:
        """Each figure's file name → its caption: the Pareto figure, then each contour's
        small multiples of each signal."""
        figures: dict[str, str] = {PARETO: "force against tangential error, every case"}
        for contour in self.contours():
            for word in SIGNALS.values():
                figures[f"fig_{contour}_{word}.png"] = (
                    f"{self.suite.titles.get(contour, contour)}: {word}, every variation"
                )
        return figures

    def outputs(self, out: Path) -> dict[Path, object]:
        """path → write(temporary path): the figures, leaderboard.md, leaderboard.html
        (output_names, in that order)."""
        figures = self.captions()
        made = {PARETO: self.pareto_figure()}
        for contour, cases in self.contours().items():
            for signal, word in SIGNALS.items():
                made[f"fig_{contour}_{word}.png"] = self.small_multiples(
                    out, contour, cases, signal
                )
        images = {}
        for name, figure in made.items():
            buffer = io.BytesIO()
            figure.savefig(buffer, format="png")
            images[name] = buffer.getvalue()
        writes: dict[Path, object] = {
            out / name: (lambda tmp, b=data: tmp.write_bytes(b)) for name, data in images.items()
        }
        md, page = self.markdown(figures) + "\n", self.html(figures, images)
        writes[out / "leaderboard.md"] = lambda tmp: tmp.write_text(md, encoding="utf-8")
        writes[out / "leaderboard.html"] = lambda tmp: tmp.write_text(page, encoding="utf-8")
        return writes


# Click a heading to sort its table by that column (numbers by value), again to reverse.
SORT_SCRIPT = """<script>
document.querySelectorAll('table.sortable th').forEach(function (th, col) {
  th.addEventListener('click', function () {
    var table = th.closest('table'), body = table.tBodies[0];
    var index = Array.prototype.indexOf.call(th.parentNode.children, th);
    var up = th.dataset.order !== 'up';
    th.parentNode.querySelectorAll('th').forEach(function (h) { delete h.dataset.order; });
    th.dataset.order = up ? 'up' : 'down';
    var rows = Array.prototype.slice.call(body.rows);
    rows.sort(function (a, b) {
      var x = a.cells[index].dataset.v, y = b.cells[index].dataset.v;
      var nx = parseFloat(x), ny = parseFloat(y);
      var c = (!isNaN(nx) && !isNaN(ny)) ? nx - ny : x.localeCompare(y);
      return up ? c : -c;
    });
    rows.forEach(function (r) { body.appendChild(r); });
  });
});
</script>"""
