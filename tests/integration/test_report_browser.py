"""report.html in a real browser (issue 16): headless Chromium from the system's packages, driven by
Playwright with that browser (``executable_path``; no ``playwright install``).

The page is the one ``Study.save`` writes for the default study (the session's default
calibration and sweep: 0…1000 N·m/rad in steps of 10, 100 cycle samples); the design-map page adds
a small design map of the same calibration. Every number read back from the page is compared
with results.nc read back from disk:

- the values the page plotted (its state, ``exotendonReport.plotted``) within half a
  quantization step, ``scale / 2`` = 2.5e-5 of the variable's peak (payload.QUANT_STEPS);
- the SVG paths themselves, inverted through the axis scale, within half the paths' 0.01 px
  rounding plus that quantization;
- the text tables (4 significant digits) within 5e-4 relative plus the quantization.

Without a browser (no Playwright, no /usr/bin/chromium) the tests skip and say why; under
``EXOTENDON_REQUIRE_SHARED_DATA=1`` (CI, .ci/run) that is a failure. The screenshot at the
optimum is written to ``test-artifacts/report_optimum.png`` (git-ignored) and to pytest's tmp.
"""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

REPO_ROOT = Path(__file__).resolve().parents[2]
ARTIFACTS = REPO_ROOT / "test-artifacts"
CHROMIUM = Path(os.environ.get("EXOTENDON_CHROMIUM", "/usr/bin/chromium"))
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]
#: Relative error of a 4-significant-digit table cell.
TABLE_RTOL = 5e-4
#: SVG path coordinates are written with 2 decimals: half a step.
PIXEL_TOL = 0.005 + 1e-9
CYCLE_VARS = ("mtu_force", "activation", "muscle_moment", "mtu_power", "metabolic_power")


def _no_browser(reason: str):
    if os.environ.get("EXOTENDON_REQUIRE_SHARED_DATA") == "1":
        pytest.fail(f"EXOTENDON_REQUIRE_SHARED_DATA=1 (CI) but the browser test cannot run: {reason}")
    pytest.skip(reason)


@pytest.fixture(scope="module")
def chromium():
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        _no_browser("Playwright for Python is not installed (pip install -e '.[test]')")
    if not CHROMIUM.is_file():
        _no_browser(f"no Chromium at {CHROMIUM} (Debian: apt-get install chromium; or set EXOTENDON_CHROMIUM)")
    with sync_playwright() as p:
        try:
            browser = p.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        except Exception as exc:  # noqa: BLE001 (any launch failure means: no usable browser here)
            _no_browser(f"Chromium at {CHROMIUM} does not start: {str(exc).splitlines()[0]}")
        yield browser
        browser.close()


@pytest.fixture(scope="module")
def study_folder(tmp_path_factory, default_calibration, default_sweep):
    """What ``exotendon run`` writes for the default study (report.html by the study writer)."""
    from exotendon.config import StudySettings
    from exotendon.study import Study

    from exotendon import plots

    from tests.conftest import TINY_PNG

    def not_drawn(make, data, path, dpi):  # plots._draw without the figure: TINY_PNG at its path
        Path(path).write_bytes(TINY_PNG)

    folder = tmp_path_factory.mktemp("browser") / "run"
    # the page does not show figures/*.png: not drawn, nor made (~0.07 CPU-s a figure; the figure
    # functions on the default study are run by the end-to-end tests). The folder's other files
    # (results.nc, summary.json, report.html) are those of a run that draws them.
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(plots, "_draw", not_drawn)
        Study.from_results(default_calibration, default_sweep, StudySettings()).save(folder)
    return folder


@pytest.fixture(scope="module")
def results(study_folder):
    """results.nc read back: (sweep, calibration time series)."""
    from exotendon.study import read_results

    return read_results(study_folder / "results.nc")


@pytest.fixture(scope="module")
def tab(chromium):
    """The module's browser tab (1280 × 1000): each :class:`Page` loads its page afresh in it.
    A new tab per page cost the browser twice the CPU of a new document in this one (a new
    renderer process, and the window's top-chrome WebUI renderer: ~1.0 against ~0.5 CPU-s per
    page; measured 2026-12-17)."""
    t = chromium.new_page(viewport={"width": 1280, "height": 1000})
    yield t
    t.close()


class Page:
    """A report page loaded afresh in ``tab``, with the console errors and the requests it made.

    Afresh as in a new tab: a new document (DOM, scripts, their state) after about:blank, so that
    nothing of the tab's last document is restored (form state, scroll position), with the mouse
    back at (0, 0), where a new tab has it. :meth:`close` stops recording."""

    def __init__(self, tab, path: Path):
        self.errors: list[str] = []
        self.requests: list[str] = []
        self.page = tab
        tab.goto("about:blank")
        tab.mouse.move(0, 0)
        self._listeners = [
            ("console", lambda m: self.errors.append(f"console.{m.type}: {m.text}") if m.type in ("error", "warning") else None),
            ("pageerror", lambda e: self.errors.append(f"page error: {e}")),
            ("request", lambda r: self.requests.append(r.url)),
        ]
        for event, listener in self._listeners:
            tab.on(event, listener)
        self.url = path.resolve().as_uri()
        self.page.goto(self.url)
        self.page.wait_for_selector("html[data-ready='1']", timeout=20000)

    def close(self) -> None:
        for event, listener in self._listeners:
            self.page.remove_listener(event, listener)

    def js(self, expression: str, arg=None):
        return self.page.evaluate(expression, arg)

    @property
    def index(self) -> int:
        return int(self.js("window.exotendonReport.state.index"))

    def stiffness(self) -> float:
        return float(self.js("window.exotendonReport.data.stiffness[window.exotendonReport.state.index]"))


@pytest.fixture()
def page(tab, study_folder):
    p = Page(tab, study_folder / "report.html")
    yield p
    p.close()


def _read_tables(p: Page) -> dict:
    """What test_text_tables_match_results_nc reads, after it sets the slider to index 10."""
    p.js("window.exotendonReport.setIndex(10)")
    out = {"j": p.stiffness(), "tables": {}, "scales": {}}
    scales = _scales(p)
    for var in CYCLE_VARS:
        out["tables"][var] = _table(p, f"table-{var}")
        out["scales"][var] = [_step(scales, var, muscle=i) for i in range(scales[("cycle_series", var)].size)]
    out["tables"]["joint_moment"] = _table(p, "table-joint_moment")
    for var in ("assistance_moment", "biological_moment"):
        out["scales"][var] = _step(scales, var, "joint_series")
    out["tables"]["energy"] = _table(p, "table-energy")
    for var in ("total_metabolic_energy", "metabolic_energy"):
        out["scales"][var] = float(p.js("(v) => window.exotendonReport.data.energy[v].scale", var))
    out["summary"] = p.page.locator("#selection-summary").text_content()
    return out


def _read_hover(p: Page) -> dict:
    """What test_hover_shows_value_and_unit reads: the tooltip at x = 50 % of the gait cycle."""
    box = p.page.locator("#chart-mtu_force svg").bounding_box()
    # x = 50 % of the gait cycle: viewBox 560 wide, plot from 64 to 546
    x = box["x"] + (64 + 0.5 * (546 - 64)) / 560 * box["width"]
    p.page.mouse.move(x, box["y"] + box["height"] / 2)
    tip = p.page.locator("#chart-mtu_force .tooltip")
    text = tip.inner_text()  # one line per series (<br>)
    return {"visible": tip.is_visible(), "text": text, "j": p.stiffness(), "scale": _scale(p, "mtu_force", muscle=0)}


def _read_optimum_screenshot(p: Page) -> dict:
    """What test_screenshot_at_the_optimum reads: the index after the best-stiffness button, the PNG."""
    p.page.locator("#to-optimum").click()
    index, initial = p.index, p.js("window.exotendonReport.data.initial_index")
    return {"index": index, "initial_index": initial, "png": p.page.screenshot(full_page=False)}


@pytest.fixture(scope="module")
def read_once(tab, study_folder):
    """One load of report.html for the tests that only read it: what each of them reads, recorded
    in the order a fresh page would see it (the opening state; the best-stiffness button and the
    screenshot; the tooltip at the opening stiffness; the tables at index 10).

    Each of these tests loaded the page afresh only to read it (~0.5 CPU-s of browser per load).
    The console errors and requests are recorded over the whole visit (the load and everything
    the reads did): a superset of what each test's own load saw. The tests that move the
    slider or the muscle toggles and then check the drawing (slider, toggle, design map) keep a
    fresh page of their own."""
    p = Page(tab, study_folder / "report.html")
    try:
        at_load = {
            "decimated": p.js("window.exotendonReport.data.decimation.decimated"),
            "n_stiffness": p.js("window.exotendonReport.data.stiffness.length"),
            "stiffness": p.stiffness(),
            "aria_valuetext": p.page.locator("#stiffness").get_attribute("aria-valuetext"),
        }
        recorded = {"load": at_load, "screenshot": _read_optimum_screenshot(p), "hover": _read_hover(p),
                    "tables": _read_tables(p)}
    finally:
        p.close()
    recorded.update(errors=p.errors, requests=p.requests, url=p.url)
    return recorded


def _scale(p: Page, var: str, block: str = "cycle_series", muscle: int | None = None) -> float:
    """The quantization step of ``var`` at the selected stiffness (of one muscle's curve, or the
    largest over the muscles)."""
    steps = p.js("([v, b]) => { const R = window.exotendonReport;"
                 " return R.data[b].filter(s => s.name === v)[0].scale[R.state.index]; }", [var, block])
    steps = np.atleast_1d(np.asarray(steps, dtype=float))
    return float(steps.max() if muscle is None else steps[muscle])


def _scales(p: Page) -> dict[tuple[str, str], np.ndarray]:
    """The quantization steps of every series of the cycle and joint blocks at the selected
    stiffness, read in one call: ``{(block, var): steps}`` (what :func:`_scale` reads one by one)."""
    steps = p.js("() => { const R = window.exotendonReport, out = {};"
                 " for (const b of ['cycle_series', 'joint_series']) for (const s of R.data[b]) {"
                 " const key = b + '/' + s.name; if (!(key in out) && s.scale) out[key] = s.scale[R.state.index]; }"
                 " return out; }")
    return {tuple(key.split("/", 1)): np.atleast_1d(np.asarray(v, dtype=float)) for key, v in steps.items()}


def _step(scales: dict, var: str, block: str = "cycle_series", muscle: int | None = None) -> float:
    """:func:`_scale` from the steps :func:`_scales` read."""
    steps = scales[(block, var)]
    return float(steps.max() if muscle is None else steps[muscle])


def _close_to_table(cells: np.ndarray, want: np.ndarray, step: float, what: str) -> None:
    """|table − results.nc| ≤ half a quantization step + the table's 4-digit rounding."""
    err = np.abs(cells - want)
    allowed = 0.5 * step * (1 + 1e-9) + TABLE_RTOL * np.abs(cells) + 1e-12
    assert np.all(err <= allowed), f"{what}: worst |table − results.nc| = {err.max():.3g} at {int(np.argmax(err - allowed))}"


def _check_plotted(p: Page, sweep: xr.Dataset, j: float) -> None:
    """The page's plotted cycle curves equal results.nc at stiffness ``j`` (all muscles shown)."""
    plotted = p.js("window.exotendonReport.plotted")
    scales = _scales(p)
    cycle = sweep["cycle"].values
    for var in CYCLE_VARS:
        got = plotted[var]
        np.testing.assert_allclose(got["x"], cycle, rtol=0, atol=1e-12)
        for i, m in enumerate(sweep["muscle"].values):
            tol = 0.5 * _step(scales, var, muscle=i) * (1 + 1e-9)
            want = sweep[var].sel(stiffness=j, muscle=m).values
            np.testing.assert_allclose(got["series"][str(m)], want, rtol=0, atol=tol, err_msg=f"{var} {m} at J = {j}")
    for var in ("assistance_moment", "biological_moment"):
        tol = 0.5 * _step(scales, var, "joint_series")
        np.testing.assert_allclose(plotted["joint_moment"]["series"][var], sweep[var].sel(stiffness=j).values,
                                   rtol=0, atol=tol * (1 + 1e-9), err_msg=f"{var} at J = {j}")


def _svg_values(p: Page, chart: str, series: str) -> np.ndarray:
    """The y values of a drawn path, read back from its SVG coordinates through the axis scale."""
    info = p.js("""([c, s]) => {
        const svg = document.querySelector('#chart-' + c + ' svg');
        const path = svg.querySelector("path.series[data-series='" + s + "']");
        return {d: path.getAttribute('d'), ...svg.dataset};
    }""", [chart, series])
    ys = np.array([float(y) for y in re.findall(r"[ML][-\d.]+,([-\d.]+)", info["d"])])
    y0, y1, py0, py1 = (float(info[k]) for k in ("y0", "y1", "py0", "py1"))
    return y0 + (ys - py0) / (py1 - py0) * (y1 - y0), abs((y1 - y0) / (py1 - py0))


def _table(p: Page, table_id: str) -> tuple[list[str], np.ndarray]:
    head, rows = p.js("""(id) => {
        const t = document.getElementById(id);
        return [[...t.querySelectorAll('thead th')].map(h => h.textContent),
                [...t.querySelectorAll('tbody tr')].map(r => [...r.children].map(c => c.textContent))];
    }""", table_id)
    return head, np.array([[float(c) for c in row] for row in rows])


@pytest.mark.parametrize("ci", ["1", ""])
def test_without_a_browser_it_skips_or_fails_under_ci(monkeypatch, ci):
    monkeypatch.setenv("EXOTENDON_REQUIRE_SHARED_DATA", ci)
    expected = pytest.fail.Exception if ci == "1" else pytest.skip.Exception
    with pytest.raises(expected, match="no Chromium"):
        _no_browser("no Chromium at /nowhere")


def test_page_loads_offline_without_console_errors(read_once, results):
    sweep, _ = results
    page = read_once["load"]
    assert read_once["errors"] == []
    assert read_once["requests"] == [read_once["url"]]  # the file itself, nothing else
    assert page["decimated"] is False
    assert page["n_stiffness"] == sweep.sizes["stiffness"] == 101
    # it opens at the best grid stiffness
    assert page["stiffness"] == pytest.approx(float(sweep["optimal_stiffness"].attrs["grid_stiffness"]))
    assert page["aria_valuetext"] == f"J = {page['stiffness']:g} N·m/rad"


def test_slider_moves_the_plotted_data_to_results_nc(page, results):
    sweep, _ = results
    grid = sweep["stiffness"].values
    slider = page.page.locator("#stiffness")
    slider.focus()
    slider.press("Home")
    assert page.index == 0 and page.stiffness() == 0.0
    _check_plotted(page, sweep, 0.0)
    for _ in range(3):
        slider.press("ArrowRight")
    assert page.stiffness() == grid[3]
    _check_plotted(page, sweep, float(grid[3]))
    page.js("window.exotendonReport.setIndex(50)")  # J = 500
    assert page.stiffness() == 500.0
    _check_plotted(page, sweep, 500.0)
    slider.press("End")
    assert page.stiffness() == grid[-1]
    _check_plotted(page, sweep, float(grid[-1]))
    # the curves differ between stiffnesses (the test could fail), and the drawn paths are the data
    a0 = sweep["muscle_moment"].sel(stiffness=0.0, muscle="gluteus_maximus").values
    a1 = sweep["muscle_moment"].sel(stiffness=grid[-1], muscle="gluteus_maximus").values
    assert np.max(np.abs(a1 - a0)) > 100 * _scale(page, "muscle_moment")
    assert page.js("window.exotendonReport.plotted.muscle_moment.series.gluteus_maximus[40]") != pytest.approx(a0[40])
    for var in ("mtu_force", "muscle_moment"):
        for m in ("iliopsoas", "hamstrings"):
            i = [str(x) for x in sweep["muscle"].values].index(m)
            drawn, per_px = _svg_values(page, var, m)
            np.testing.assert_allclose(drawn, sweep[var].sel(stiffness=grid[-1], muscle=m).values, rtol=0,
                                       atol=PIXEL_TOL * per_px + 0.5 * _scale(page, var, muscle=i))
    marker = page.page.locator("#chart-energy .stiffness-marker")
    assert float(marker.get_attribute("data-x")) == grid[-1]


def test_text_tables_match_results_nc(read_once, results):
    sweep, _ = results
    read = read_once["tables"]  # after setIndex(10)
    j = read["j"]
    assert j == 100.0
    muscles = [str(m) for m in sweep["muscle"].values]
    for var in CYCLE_VARS:
        head, cells = read["tables"][var]
        assert len(head) == 1 + len(muscles) and head[0] == "gait cycle (%)"
        np.testing.assert_allclose(cells[:, 0], sweep["cycle"].values, rtol=TABLE_RTOL)
        for i, m in enumerate(muscles):
            want = sweep[var].sel(stiffness=j, muscle=m).values
            _close_to_table(cells[:, 1 + i], want, read["scales"][var][i], f"table {var} {m}")
        units = sweep[var].attrs["units"]
        if units != "1":
            assert head[1].endswith(f"({units})")
    head, cells = read["tables"]["joint_moment"]
    for i, var in enumerate(("assistance_moment", "biological_moment")):
        _close_to_table(cells[:, 1 + i], sweep[var].sel(stiffness=j).values, read["scales"][var], f"table {var}")
    np.testing.assert_allclose(cells[:, 3], sweep["target_hip_moment"].values, rtol=TABLE_RTOL,
                               atol=float(np.abs(sweep["target_hip_moment"]).max()) / 4e4)
    head, cells = read["tables"]["energy"]
    assert cells.shape == (1, 2 + len(muscles)) and cells[0, 0] == j
    # the energy block is quantized over the whole grid (one scale per variable, payload.quantized)
    energy_step = read["scales"]["total_metabolic_energy"]
    _close_to_table(cells[0, 1:2], np.array([float(sweep["total_metabolic_energy"].sel(stiffness=j))]),
                    float(energy_step), "energy table total")
    muscle_step = read["scales"]["metabolic_energy"]
    _close_to_table(cells[0, 2:], sweep["metabolic_energy"].sel(stiffness=j).values, float(muscle_step),
                    "energy table per muscle")
    summary = read["summary"]
    assert f"{float(sweep['total_metabolic_energy'].sel(stiffness=j)):.4g} J" in summary


def test_muscle_toggle_hides_its_lines_and_columns(page):
    page.page.locator("input[data-muscle='rectus_femoris']").uncheck()
    assert page.page.locator("#chart-mtu_force path.series[data-series='rectus_femoris']").count() == 0
    assert page.page.locator("#chart-mtu_force path.series[data-series='iliopsoas']").count() == 1
    assert "rectus_femoris" not in page.js("window.exotendonReport.plotted.mtu_force.series")
    assert page.page.locator("#table-mtu_force thead th").count() == 4
    page.page.locator("input[data-muscle='rectus_femoris']").check()
    assert page.page.locator("#table-mtu_force thead th").count() == 5


def test_hover_shows_value_and_unit(read_once, results):
    sweep, _ = results
    read = read_once["hover"]  # the tooltip at x = 50 % of the gait cycle, at the opening stiffness
    text = read["text"]  # one line per series (<br>)
    assert read["visible"] and "gait cycle = 50 %" in text
    j = read["j"]
    f = float(sweep["mtu_force"].sel(stiffness=j, muscle="iliopsoas", cycle=50.0))
    shown = re.search(r"Iliopsoas: ([-+\d.e]+) N$", text, re.M)
    assert shown, text
    _close_to_table(np.array([float(shown.group(1))]), np.array([f]), read["scale"], "tooltip")


def test_screenshot_at_the_optimum(read_once, tmp_path):
    read = read_once["screenshot"]  # after a click on the best-stiffness button
    assert read["index"] == read["initial_index"]
    shot = tmp_path / "report_optimum.png"
    shot.write_bytes(read["png"])
    data = shot.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000
    ARTIFACTS.mkdir(exist_ok=True)
    shutil.copyfile(shot, ARTIFACTS / "report_optimum.png")


def test_design_map_cell_sets_the_slider_and_the_engagement_angle(tab, default_calibration, study_folder, results,
                                                                   tmp_path):
    import json

    from exotendon.design import design_map
    from exotendon.report import render_report, report_payload

    sweep, ts = results
    dm = design_map(default_calibration, np.arange(0.0, 1001.0, 100.0), np.deg2rad([-10.0, -5.0, 0.0, 5.0, 10.0]))
    summary = json.loads((study_folder / "summary.json").read_text())
    path = tmp_path / "report_design.html"
    path.write_text(render_report(summary, report_payload(sweep, summary, timeseries=ts, design=dm)), encoding="utf-8")
    p = Page(tab, path)
    try:
        assert p.errors == [] and p.requests == [p.url]
        cell = p.page.locator("#design-map rect.cell[data-j='500'][data-theta='5']")
        cell.click()
        assert p.stiffness() == 500.0
        assert p.js("window.exotendonReport.state.theta") == pytest.approx(5.0)
        text = p.page.locator("#selection-summary").text_content()
        want = float(dm["metabolic_change_percent"].sel(stiffness=500.0).isel(engagement_angle=3))
        shown = re.search(r"θe = 5°: ([-+\d.e]+) %", text)
        assert shown, text
        _close_to_table(np.array([float(shown.group(1))]), np.array([want]),
                        float(np.abs(dm["metabolic_change_percent"]).max()) / 2e4, "design cell")
        _check_plotted(p, sweep, 500.0)  # the curves follow the slider
        assert "design map at J = 500" in p.page.locator("#desc-design").text_content()
        head, cells = _table(p, "table-design")
        np.testing.assert_allclose(cells[:, 0], np.rad2deg(dm["engagement_angle"].values), atol=1e-9)
        np.testing.assert_allclose(cells[:, 1], dm["metabolic_change_percent"].sel(stiffness=500.0).values,
                                   rtol=TABLE_RTOL, atol=float(np.abs(dm["metabolic_change_percent"]).max()) / 4e4)
        # keyboard: focus the map, step one engagement angle up
        p.page.locator("#design-map svg").press("ArrowUp")
        assert p.js("window.exotendonReport.state.theta") == pytest.approx(10.0)
    finally:
        p.close()
