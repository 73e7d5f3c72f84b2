"""The package's layering (docs/architecture.md), checked from the source with ``ast``:

- every module under ``src/exotendon`` is in :data:`LAYERS` (a new module must be added there; a
  submodule of a package takes the package's layer unless it is listed itself);
- imports (module-level, function-level and ``TYPE_CHECKING`` ones alike) go only downwards, or
  sideways within a layer without a cycle;
- no module imports a private (underscore) name of another exotendon module (private *modules*
  such as ``_fields`` are fine: their public names are the interface);
- no module is over :data:`MAX_LINES` lines, and no public function or method takes more than
  :data:`MAX_KEYWORDS` keyword arguments (parameters with a default or keyword-only; the
  leading positional parameters without a default are the primary inputs, ``self``/``cls`` and
  ``*args``/``**kwargs`` are not counted). The rule is about the functions one *writes*: a
  ``def`` at module level or in a public class, ``__init__`` included when it is written out. The
  ``__init__`` a ``@dataclass`` generates is not counted: a settings or record dataclass (e.g.
  ``opensim.OsimModelSpec``, ``CalibrationSettings``) is the settings object that the rule asks
  solver knobs to go into, and its fields are read by name. The command functions of the CLI
  (decorated with ``@app.command``) are not API functions: their parameters are the command's
  options (docs/cli.md), and they are exempt.

:data:`KNOWN_OFFENDERS` is empty since the merge of issue 9; a rule that must be broken for a
while is listed there with the reason.
"""

from __future__ import annotations

import ast
from collections import defaultdict
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / "src" / "exotendon"

#: Layer of each module or package (``exotendon.<name>``); imports go only downwards.
LAYERS: dict[str, int] = {
    # 0 foundation
    "exotendon": 0,  # the package root: __version__ and the lazy API table only
    "errors": 0, "names": 0, "_fields": 0, "_json": 0, "_files": 0, "schemas": 0, "resources": 0, "numerics": 0,
    "_progress": 0,  # ProgressReporter: the calibration's and the sweep's staged progress
    "_lazy": 0,  # PEP 562 lazy public names of the calibration, population and sensitivity packages
    # 1 data and curves
    "curves": 1, "readers": 1, "gait": 1,
    # 2 model: parameters and their muscle table, the MTU and its forward model, geometry and
    #   muscle paths, spring, energy, activation
    "parameters": 2, "muscle_table": 2, "muscle": 2, "_mtu": 2, "_forward": 2, "geometry": 2, "paths": 2,
    "path_fit": 2, "spring": 2, "energy": 2, "activation": 2, "emg": 2,
    "anatomical_model": 2, "osim_anatomy": 2,  # issue 10: the subject's anatomy as muscles and a
    #   path geometry; osim_anatomy (NumPy at import, opensim inside its functions) is read by the
    #   calibration's `ModelSettings.osim`, so it sits below the calibration
    # 3 studies: calibration, redistribution (and its QP), the sweep (kernel, Dataset), design (grid)
    "calibration": 3, "redistribution": 3, "_qp": 3, "_qp_jit": 3, "_sweep_jit": 3, "stiffness_sweep": 3, "_sweep_kernel": 3,
    "_sweep_dataset": 3, "design": 3, "_design_grid": 3,
    "sweep_settings": 3,  # the [sweep] settings, read by config without the sweep kernels
    "_fiber_jit": 3, "_curve_blocks": 3, "_jit_scalars": 3,  # issue 13: the compiled fiber-state passes of the sweep
    "_so_jit": 3, "_so_linear": 3,  # issue 13: the static optimization's fused fixed-point step
    "_seed_jit": 3, "_seed_iteration": 3,  # issue 13: the seed iteration, evaluated only where it moved
    "_so_final": 3,  # issue 13: the static optimization's final state where it differs from the slack spring's
    "energy_comparison": 3,  # issue 14: the sweep's energy under every metabolic model
    "moment_decomposition": 3,  # issue 10: passive / active decomposition of a sweep
    # 4 I/O of studies and settings: OpenSim files and models,
    #   the study settings (config imports the settings classes of layers 1-3)
    "opensim": 4, "opensim_io": 4, "config": 4,
    # issue 15: the dask runner and Zarr store; virtual populations and global sensitivity (their
    #   settings are [cluster], [population], [sensitivity] tables of config, same layer, no cycle)
    "cluster": 4, "population": 4, "global_sensitivity": 4,
    # 5 outputs: the study object writes figures and the report, so it sits beside them
    #   (it imports plots and report; they never import it)
    "plots": 5, "report": 5, "study": 5,
    "population.plots": 5, "global_sensitivity.plots": 5,  # issue 15: their figures
    # 6 command line
    "cli": 6, "cli_guards": 6, "cli_options": 6, "cli_progress": 6, "__main__": 6,
    "cli_verify": 6,  # issue 14: verify-opensim, registered on cli.app
    "cli_population": 6,  # issue 15: population, sensitivity, design --robust
}

MAX_LINES = 600
MAX_KEYWORDS = 8

#: Modules allowed to break a rule for a while: rule -> module names (``exotendon.``-relative,
#: dotted), each with its reason. Empty since the merge of issue 9.
KNOWN_OFFENDERS: dict[str, set[str]] = {"lines": set(), "keywords": set(), "private": set(), "layers": set()}


def _modules() -> dict[str, Path]:
    """Dotted module name (``exotendon``-relative; ``exotendon`` for the root) -> file."""
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(PACKAGE).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts) or "exotendon"] = path
    return out


MODULES = _modules()


def _is_module(dotted: str) -> bool:
    return dotted in MODULES


def layer_of(module: str) -> int | None:
    """The layer of a module: its own entry, else its package's (None: not in the table)."""
    parts = module.split(".")
    for k in range(len(parts), 0, -1):
        name = ".".join(parts[:k])
        if name in LAYERS:
            return LAYERS[name]
    return None


def _unit(module: str) -> str:
    """The table entry a module belongs to (itself or its package)."""
    parts = module.split(".")
    for k in range(len(parts), 0, -1):
        if ".".join(parts[:k]) in LAYERS:
            return ".".join(parts[:k])
    return module


def _package_of(module: str, path: Path) -> list[str]:
    parts = [] if module == "exotendon" else module.split(".")
    return parts if path.name == "__init__.py" else parts[:-1]


def _resolve(module: str, path: Path, node: ast.ImportFrom) -> list[str] | None:
    """The ``exotendon``-relative parts of the module an ImportFrom names (None: not exotendon)."""
    if node.level == 0:
        if node.module is None or not (node.module == "exotendon" or node.module.startswith("exotendon.")):
            return None
        return node.module.split(".")[1:]
    base = _package_of(module, path)
    base = base[: len(base) - (node.level - 1)] if node.level > 1 else base
    return base + (node.module.split(".") if node.module else [])


def imports(module: str, path: Path) -> list[tuple[str, str | None, int]]:
    """``(imported module, imported name or None, line)`` for every exotendon import of a file."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name == "exotendon" or alias.name.startswith("exotendon."):
                    found.append((".".join(alias.name.split(".")[1:]) or "exotendon", None, node.lineno))
        elif isinstance(node, ast.ImportFrom):
            parts = _resolve(module, path, node)
            if parts is None:
                continue
            source = ".".join(parts) or "exotendon"
            for alias in node.names:
                sub = ".".join(parts + [alias.name])
                if _is_module(sub):
                    found.append((sub, None, node.lineno))  # `from . import plots`: a module
                else:
                    found.append((source, alias.name, node.lineno))
    return found


def _offenders(rule: str, problems: dict[str, list[str]]) -> list[str]:
    """The problems of modules not in the allow-list, plus allow-listed modules that no longer
    break the rule (remove them from :data:`KNOWN_OFFENDERS`)."""
    allowed = KNOWN_OFFENDERS[rule]
    stale = [f"{m}: in KNOWN_OFFENDERS[{rule!r}] but no longer breaks the rule; remove it"
             for m in sorted(allowed) if not problems.get(m)]
    return [f"{m}: {p}" for m, ps in sorted(problems.items()) if m not in allowed for p in ps] + stale


def test_every_module_has_a_layer():
    unknown = [m for m in MODULES if layer_of(m) is None]
    assert unknown == [], f"add these modules to LAYERS in {Path(__file__).name}: {unknown}"


def test_imports_go_only_downwards_or_sideways_without_a_cycle():
    problems: dict[str, list[str]] = defaultdict(list)
    graph: dict[str, set[str]] = defaultdict(set)
    for module, path in MODULES.items():
        here = layer_of(module)
        if here is None:
            problems[module].append("not in LAYERS (test_every_module_has_a_layer)")
            continue
        for target, _name, line in imports(module, path):
            if _unit(target) == _unit(module) or target == "exotendon":
                continue
            there = layer_of(target)
            if there is None:
                problems[module].append(f"line {line}: imports {target}, which is not a module in LAYERS")
            elif there > here:
                problems[module].append(f"line {line}: layer {here} imports {target} (layer {there})")
            else:
                graph[_unit(module)].add(_unit(target))
    assert _offenders("layers", problems) == []
    # no cycle among the table's units (sideways imports within a layer included)
    state: dict[str, int] = {}

    def visit(node: str, trail: list[str]) -> None:
        state[node] = 1
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                pytest.fail(f"import cycle: {' -> '.join(trail + [node, nxt])}")
            if nxt not in state:
                visit(nxt, trail + [node])
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node, [])


def test_no_module_imports_a_private_name_of_another():
    problems: dict[str, list[str]] = defaultdict(list)
    for module, path in MODULES.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        aliases = {}  # local name -> exotendon module, for `from . import report` then `report._x`
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                parts = _resolve(module, path, node)
                if parts is None:
                    continue
                for alias in node.names:
                    sub = ".".join(parts + [alias.name])
                    if _is_module(sub):
                        aliases[alias.asname or alias.name] = sub
                    elif alias.name.startswith("_") and not alias.name.startswith("__"):
                        problems[module].append(f"line {node.lineno}: imports {alias.name} from {'.'.join(parts)}")
        for node in ast.walk(tree):
            if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in aliases
                    and node.attr.startswith("_") and not node.attr.startswith("__")
                    and not _is_module(f"{aliases[node.value.id]}.{node.attr}")):
                problems[module].append(f"line {node.lineno}: uses {aliases[node.value.id]}.{node.attr}")
    assert _offenders("private", problems) == []


def test_no_module_is_over_600_lines():
    problems = {m: [f"{n} lines"] for m, p in MODULES.items() if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_LINES}
    assert _offenders("lines", problems) == []


def keyword_count(fn: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    """Keyword arguments of a function: keyword-only ones plus positional ones with a default
    (``self``/``cls`` and the leading positional inputs without a default are not counted)."""
    positional = fn.args.posonlyargs + fn.args.args
    with_default = len(fn.args.defaults)
    return len(fn.args.kwonlyargs) + with_default - sum(1 for a in positional[len(positional) - with_default:]
                                                        if a.arg in ("self", "cls"))


def test_keyword_count_counts_defaults_and_keyword_only_arguments():
    fn = ast.parse("def f(gait, settings=None, *, a=1, b, **kw): pass").body[0]
    assert keyword_count(fn) == 3


def _is_cli_command(fn: ast.FunctionDef | ast.AsyncFunctionDef) -> bool:
    """``@app.command()`` / ``@app.command("name")``: a typer command of the CLI."""
    for dec in fn.decorator_list:
        call = dec.func if isinstance(dec, ast.Call) else dec
        if isinstance(call, ast.Attribute) and call.attr == "command":
            return True
    return False


def test_no_public_function_takes_more_than_8_keyword_arguments():
    problems: dict[str, list[str]] = defaultdict(list)
    for module, path in MODULES.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        scopes = [(None, tree.body)] + [(c.name, c.body) for c in tree.body
                                        if isinstance(c, ast.ClassDef) and not c.name.startswith("_")]
        for owner, body in scopes:
            for fn in body:
                if not isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    continue
                public = not fn.name.startswith("_") or (owner is not None and fn.name == "__init__")
                if public and not _is_cli_command(fn) and (n := keyword_count(fn)) > MAX_KEYWORDS:
                    problems[module].append(f"{owner + '.' if owner else ''}{fn.name} takes {n} keyword arguments")
    assert _offenders("keywords", problems) == []


def test_the_checks_see_a_violation():
    """The checks can fail: a made-up upward import and a private-name import are reported."""
    fake = PACKAGE / "gait.py"
    node = ast.parse("from .cli import _backend").body[0]
    parts = _resolve("gait", fake, node)
    assert parts == ["cli"] and layer_of(".".join(parts)) > layer_of("gait")
    assert imports("plots.paper", PACKAGE / "plots" / "paper.py")  # finds the package's imports
    assert layer_of("plots.paper") == LAYERS["plots"] and layer_of("nonexistent") is None
