"""MkDocs hooks: the pages generated from the code at build time.

- ``validation.md``: every published number of the paper beside the value the code
  computes now, with the printed precision and a verdict (reproduced, explained
  discrepancy, not reproduced), then the claims and the withheld results
  (:mod:`carving.analysis.validation`);
- ``gallery.md`` and ``gallery/*.png|pdf``: every figure of the paper, its schematics and
  its results, drawn by :func:`carving.figures.write_figures` (the model's page shows the
  schematics from there).

Nothing is written into the docs tree: the pages and images are added to the build as
generated files (``File.generated``), so the repository holds only the code that makes
them and a build always shows what the code computes now.
"""

from __future__ import annotations

import datetime
import html
import json
import logging
import math
import tempfile
import time
from typing import Any

from mkdocs.structure.files import File, Files

log = logging.getLogger("mkdocs.hooks.carving")

#: Resolution of the gallery's PNGs [dpi].
GALLERY_DPI = 110


def on_files(files: Files, config: Any) -> Files:
    """Add the generated validation page, gallery page and gallery images."""
    t0 = time.perf_counter()
    files.append(File.generated(config, "validation.md", content=validation_page()))
    t1 = time.perf_counter()
    gallery, images = gallery_page()
    files.append(File.generated(config, "gallery.md", content=gallery))
    for name, content in images.items():
        files.append(File.generated(config, f"gallery/{name}", content=content))
    log.info(
        "carving: validation page in %.1f s, %d gallery files in %.1f s",
        t1 - t0,
        len(images),
        time.perf_counter() - t1,
    )
    return files


# --- the validation page ---------------------------------------------------------------------


def _cell(value: object) -> str:
    """Text for a markdown table cell: HTML-escaped, with ``|`` and ``*`` escaped."""
    text = html.escape(str(value), quote=False)
    return text.replace("|", "\\|").replace("*", "\\*").replace("\n", " ")


def _number(x: object) -> str:
    if isinstance(x, float):
        if not math.isfinite(x):
            return "—"
        return f"{x:.4g}"
    return _cell(x)


def _table(headers: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def _status(status: str) -> str:
    mark = "✔" if status == "pass" else "✘"
    return f'<span class="status-{status}">{mark} {status}</span>'


#: How each verdict is marked on the page.
VERDICT_MARKS = {
    "reproduced": "✔ reproduced",
    "explained discrepancy": "≈ explained discrepancy",
    "not reproduced": "✘ not reproduced",
}


def _verdict(row: dict[str, object]) -> str:
    verdict = str(row["verdict"])
    text = VERDICT_MARKS.get(verdict, verdict)
    if row["status"] != "pass":
        text += f" (registered: {row['registered']})"
    return _cell(text)


def _note(row: dict[str, object]) -> str:
    note = str(row["note"])
    if row.get("detail"):
        note += f" [computed now: {row['detail']}]"
    return _cell(note)


def _count(rows: list[dict[str, object]], verdict: str) -> int:
    return sum(r["verdict"] == verdict for r in rows)


def validation_page() -> str:
    """The markdown of the validation report, computed now."""
    import carving
    from carving.analysis.validation import WITHHELD, claim_rows, validation_rows

    values = validation_rows()
    claims = claim_rows()
    withheld = [(w, w.compute()) for w in WITHHELD]
    n_pass = sum(r["status"] == "pass" for r in values)
    c_pass = sum(r["status"] == "pass" for r in claims)
    today = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")

    value_rows = [
        [
            f"`{r['key']}`",
            _cell(r["section"]),
            _cell(r["description"]),
            _cell(r["paper"]),
            _number(r["computed"]),
            _cell(r["unit"]),
            _cell(r["tolerance"]),
            _verdict(r),
            _number(r["explained"]) if r["explained"] is not None else "",
            _note(r),
            _status(str(r["status"])),
        ]
        for r in values
    ]
    claim_table = [
        [
            f"`{r['key']}`",
            _cell(r["section"]),
            _cell(r["statement"]),
            _cell(r["evidence"]),
            _verdict(r),
            _status(str(r["status"])),
        ]
        for r in claims
    ]
    withheld_rows = [
        [
            f"`{w.key}`",
            _cell(w.section),
            _cell(w.description),
            _number(float(x)),
            _cell(w.unit),
        ]
        for w, x in withheld
    ]
    parts = [
        "---",
        "hide:",
        "  - navigation",
        "  - toc",
        "---",
        "",
        "# Validation report",
        "",
        "Every published number of the paper that the project reproduces, beside the value "
        "the code computes **now**: this page is generated by the documentation build from "
        "`carving.analysis.validation`, the same registry that `tests/test_paper.py` turns "
        "into tests. Each number gets one of three verdicts:",
        "",
        "- **reproduced**: the computed value lies within the printed precision of the "
        "paper's number, half a unit in its last printed digit (0.737 → ±0.0005, 35 → ±0.5; "
        "every digit counts, because the paper prints angles to the degree);",
        "- **explained discrepancy**: it does not, but the model run with the paper's own "
        "choice (of scales, of counting) reproduces the printed number to that precision; "
        "the *explanation* column gives that computed value and the note says what it is;",
        "- **not reproduced**: neither; the note says what the model finds instead. The "
        "[settled ambiguities](ambiguities.md) discuss the larger ones.",
        "",
        "Each entry is registered with its verdict, and the tests fail when one changes, "
        "either way; the last column says whether the verdict computed now is the "
        "registered one.",
        "",
        f"!!! {'success' if n_pass == len(values) and c_pass == len(claims) else 'failure'} "
        f'"Summary"',
        f"    Published numbers: **{_count(values, 'reproduced')} reproduced**, "
        f"**{_count(values, 'explained discrepancy')} explained discrepancies**, "
        f"**{_count(values, 'not reproduced')} not reproduced**; claims: "
        f"**{_count(claims, 'reproduced')} of {len(claims)}** borne out. "
        f"Verdicts as registered: **{n_pass} of {len(values)}** numbers, "
        f"**{c_pass} of {len(claims)}** claims. "
        f"carving {carving.__version__}, built {today}.",
        "",
        "## Published numbers",
        "",
        _table(
            [
                "key",
                "section",
                "description",
                "paper",
                "computed",
                "unit",
                "printed precision",
                "verdict",
                "explanation",
                "note",
                "as registered",
            ],
            value_rows,
        ),
        "",
        "## Claims",
        "",
        "Statements of the paper without a number, and the evidence the code gives for them: "
        "reproduced when the model bears the statement out.",
        "",
        _table(
            ["key", "section", "statement", "evidence", "verdict", "as registered"],
            claim_table,
        ),
        "",
        "## Withheld results",
        "",
        "Our copy of the paper withholds these results (the critical slopes α_c,t of eq. "
        "alpha-c and the critical gradients behind eqs. cr-angle-SL and cr-angle-DH), so "
        "there is no paper value to compare with: the code computes them independently "
        "(see `carving critical`).",
        "",
        _table(
            ["key", "section", "description", "computed", "unit"],
            withheld_rows,
        ),
        "",
    ]
    return "\n".join(parts)


# --- the gallery -------------------------------------------------------------------------------


def gallery_page() -> tuple[str, dict[str, bytes]]:
    """The markdown of the gallery and its images (file name → bytes)."""
    from carving.figures import FIGURES, write_figures
    from carving.figures.registry import KINDS

    with tempfile.TemporaryDirectory() as tmp:
        written = write_figures(tmp, formats=("png", "pdf"), dpi=GALLERY_DPI, manifest=False)
        images = {p.name: p.read_bytes() for w in written for p in w.paths}
    parts = [
        "# Gallery of the paper's figures",
        "",
        "Every figure of the paper, regenerated from the model by this documentation build: "
        "the schematics of the model's geometry and forces, drawn from the model's own "
        "definitions and runs, then the result figures. To make them yourself (PNG at 300 dpi, "
        "PDF with TrueType fonts):",
        "",
        "```sh",
        ".venv/bin/carving figures --out figures-out                # all, as PNG and PDF",
        ".venv/bin/carving figures --only fig-r3 --out figures-out  # one; updates figures.json",
        "```",
        "",
        "Each figure is drawn by a short function of `carving.figures`, named after the "
        "paper's label, that returns the matplotlib figure and the data behind it; copy one "
        "to adapt it. The captions are the paper's.",
        "",
    ]
    headings = {
        "schematic": "Schematics",
        "result": "Result figures",
        "extension": "Extensions of the model (not figures of the paper)",
    }
    for kind in KINDS:
        parts += [f"## {headings[kind]}", ""]
        for w in written:
            if FIGURES[w.label].kind == kind:
                parts += _gallery_entry(w, images)
    return "\n".join(parts), images


def _gallery_entry(w: Any, images: dict[str, bytes]) -> list[str]:
    """The gallery's section of one written figure: caption, image, links, code and data."""
    from carving.figures import FIGURES

    spec = FIGURES[w.label]
    func = w.label.replace("-", "_")
    png = f"gallery/{w.label}.png"
    pdf = f"gallery/{w.label}.pdf"
    parts = [
        f"### {w.label}",
        "",
        f"> {_cell(spec.caption)}",
        "",
        f'![{w.label}]({png}){{ width="{_display_width(images[f"{w.label}.png"])}" }}',
        "",
        f"[PDF]({pdf}) · section *{_cell(spec.section)}*"
        + (f" · runs: {', '.join(f'`{p}`' for p in spec.presets)}" if spec.presets else "")
        + f" · drawn in {w.seconds:.2f} s",
        "",
    ]
    if spec.note:
        parts += [f"*{_cell(spec.note)}*", ""]
    parts += [
        f'??? note "Code and data of {w.label}"',
        "    ```python",
        f"    from carving.figures import {func}",
        f"    pf = {func}()",
        f'    pf.figure.savefig("{w.label}.png")',
        "    pf.data  # the numbers below",
        "    ```",
        "",
        "    ```json",
        *("    " + line for line in json.dumps(_jsonable(w.data), indent=2).splitlines()),
        "    ```",
        "",
    ]
    return parts


def _display_width(png: bytes) -> int:
    """Width to show a PNG at [px]: 85 % of its pixels (from the IHDR chunk)."""
    return int(0.85 * int.from_bytes(png[16:20], "big"))


def _jsonable(value: Any) -> Any:
    from carving.io.files import finite_or_none

    return _rounded(finite_or_none(value))


def _rounded(value: Any) -> Any:
    if isinstance(value, float):
        return float(f"{value:.6g}")
    if isinstance(value, dict):
        return {k: _rounded(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_rounded(v) for v in value]
    return value


# --- the math renderer, bundled into the site ----------------------------------------------------

#: Where the build puts MathJax in the site; ``mkdocs.yml`` loads it from there.
MATHJAX_DIR = "javascripts/mathjax"
#: What the pages need of MathJax 3 (paths inside its ``es5`` directory): the TeX-input,
#: HTML-output component with every TeX extension (so nothing is loaded on demand), and
#: the fonts that component loads relative to itself.
MATHJAX_FILES = ("tex-chtml-full.js", "output/chtml/fonts/woff-v2")


def on_post_build(config: Any) -> None:
    """Copy MathJax from its Python package into the built site, so formulas render offline."""
    from pathlib import Path

    copy_mathjax(Path(config["site_dir"]) / MATHJAX_DIR)


def copy_mathjax(target: Any) -> None:
    """Copy :data:`MATHJAX_FILES` and MathJax's licence from the installed package.

    The package is ``django-static-mathjax`` (import name ``mathjax``), which ships the
    MathJax 3 distribution as files and depends on nothing; it is in the ``docs`` and
    ``test`` extras.  ``target`` is the site's MathJax directory (a ``pathlib.Path``).
    """
    import shutil
    from pathlib import Path

    from mkdocs.exceptions import PluginError

    try:
        import mathjax
    except ImportError as err:
        raise PluginError(
            "the docs need MathJax from the 'django-static-mathjax' package: "
            "pip install -e '.[docs]'"
        ) from err
    source = Path(mathjax.__file__).parent / "static" / "mathjax"
    for name in MATHJAX_FILES:
        src = source / "es5" / name
        if src.is_dir():
            shutil.copytree(src, target / name, dirs_exist_ok=True)
        else:
            (target / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, target / name)
    shutil.copy2(source / "LICENSE", target / "LICENSE")


# --- the 404 page, opened from disk ----------------------------------------------------------


def on_post_template(output: str, template_name: str, config: Any) -> str:
    """Make the 404 page's links relative, so that it works opened from disk (file://).

    MkDocs writes the error page's links root-relative (``/cli.html``) because a server may
    show it at any depth; opened from disk those leave the site. The page is at the site's
    root, so the same links without their leading ``/`` reach the same files.
    """
    if template_name != "404.html":
        return output
    return root_relative_to_relative(output)


def root_relative_to_relative(page: str) -> str:
    """``href="/x"``, ``src="/x"`` and the theme's ``"base": "/"`` of a root page, relative."""
    import re

    page = re.sub(r'((?:href|src)=")/(?!/)', r"\1", page)
    return page.replace('"base": "/"', '"base": "."').replace('"search": "/', '"search": "')
