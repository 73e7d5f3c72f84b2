"""Screenshots of the interactive report at J = 0, at the optimum and at J = 500 N·m/rad.

Usage::

    exotendon run --out /tmp/x
    exotendon design --out /tmp/d                     # optional: the design map's heat map
    python scripts/report_screenshots.py /tmp/x [--design /tmp/d/design.nc] [--out test-artifacts/screenshots]

It renders the report of the run folder (with the design map when given, else the folder's own
report.html), opens it in the system's headless Chromium (``/usr/bin/chromium``, driven by
Playwright; Debian: ``apt-get install chromium``) and writes ``report_J0.png``,
``report_optimum.png`` and ``report_J500.png`` (the explorer: controls, charts and design map)
plus ``report_full_optimum.png`` (the whole page), and prints the page's size.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def page_file(run: Path, design: Path | None, out: Path) -> Path:
    """The report to photograph: the run's own, or one rendered with the design map."""
    if design is None:
        return run / "report.html"
    import xarray as xr

    from exotendon.report import render_report, report_payload
    from exotendon.study import read_results

    sweep, timeseries = read_results(run / "results.nc")
    parameters = json.loads(sweep.attrs.pop("parameter_table_json", "[]"))
    summary = json.loads((run / "summary.json").read_text())
    dm = xr.load_dataset(design)
    path = out / "report_with_design.html"
    path.write_text(render_report(summary, report_payload(sweep, summary, timeseries=timeseries, design=dm),
                                  parameters=parameters), encoding="utf-8")
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path, help="a folder written by `exotendon run`")
    parser.add_argument("--design", type=Path, help="a design.nc of `exotendon design` for the heat map")
    parser.add_argument("--out", type=Path, default=Path("test-artifacts/screenshots"))
    parser.add_argument("--chromium", default="/usr/bin/chromium")
    args = parser.parse_args()
    from playwright.sync_api import sync_playwright

    args.out.mkdir(parents=True, exist_ok=True)
    path = page_file(args.run, args.design, args.out)
    print(f"{path}: {path.stat().st_size / 1e6:.2f} MB")
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=args.chromium, args=CHROMIUM_ARGS)
        page = browser.new_page(viewport={"width": 1280, "height": 1000})
        errors: list[str] = []
        page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(path.resolve().as_uri())
        page.wait_for_selector("html[data-ready='1']")
        grid = page.evaluate("window.exotendonReport.data.stiffness")
        best = page.evaluate("window.exotendonReport.data.initial_index")
        shots = {"J0": grid.index(0.0) if 0.0 in grid else 0, "optimum": best,
                 "J500": min(range(len(grid)), key=lambda i: abs(grid[i] - 500.0))}
        for name, index in shots.items():
            page.evaluate(f"window.exotendonReport.choose({index})")  # as the slider does
            if name == "optimum" and args.design is not None:  # the map's best cell, as a click would
                page.evaluate("""() => { const o = window.exotendonReport.data.design.optimum;
                    if (o && o.engagement_angle_deg !== null) {
                        const c = document.querySelector(`#design-map rect.cell[data-theta='${o.engagement_angle_deg}'][data-j='${o.stiffness}']`);
                        if (c) { c.dispatchEvent(new MouseEvent('click', {bubbles: true})); } } }""")
                page.evaluate(f"window.exotendonReport.setIndex({index})")
            top = page.locator("#explorer").bounding_box()
            last = page.locator("#design-map" if args.design is not None else "#charts").bounding_box()
            clip = {"x": 0, "y": top["y"], "width": 1280, "height": last["y"] + last["height"] - top["y"] + 10}
            target = args.out / f"report_{name}.png"
            page.screenshot(path=str(target), full_page=True, clip=clip)
            state = page.evaluate("document.getElementById('selection-summary').textContent")
            print(f"{target}: {state}")
        page.evaluate(f"window.exotendonReport.setIndex({best})")
        page.screenshot(path=str(args.out / "report_full_optimum.png"), full_page=True)
        browser.close()
    print("console errors:", errors or "none")


if __name__ == "__main__":
    main()
