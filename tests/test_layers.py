"""The house's layers and its public face: the physics imports no input, IO or CLI code; the
package exports what a user needs; the tree points nowhere outside itself."""

import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest

import touchdown as td

ROOT = Path(__file__).parents[1]
PACKAGE = ROOT / "touchdown"
#: the layer folders, bottom first: a module imports only from its own folder and those below
LAYERS = ("core", "physics", "inputs", "execution", "studies", "interfaces")
#: libraries the physics never needs: tables, files, plots, progress bars, designs
NOT_IN_PHYSICS = ("pandas", "pyarrow", "matplotlib", "tqdm", "SALib", "scipy", "optax", "ray")
#: what `import touchdown` and `touchdown --help` must not load (they would cost seconds)
HEAVY = ("jax", "pandas", "pyarrow", "optax", "diffrax", "matplotlib", "ray", "scipy", "SALib")


def _modules() -> dict[str, Path]:
    """Every module of the package by dotted name."""
    out = {}
    for path in PACKAGE.rglob("*.py"):
        parts = path.relative_to(ROOT).with_suffix("").parts
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return out


def _imports(path: Path) -> set[str]:
    """The modules a file imports, at any depth of its code (lazy imports count)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            found.add(node.module)
            found |= {f"{node.module}.{alias.name}" for alias in node.names}
    return found


def _rank(module: str) -> int | None:
    """The layer of a touchdown module (its index in LAYERS), None for the package's top."""
    parts = module.split(".")
    return LAYERS.index(parts[1]) if len(parts) > 1 and parts[1] in LAYERS else None


def test_every_module_sits_in_a_layer_folder():
    top = {name for name in _modules() if _rank(name) is None}
    assert top == {"touchdown", "touchdown._version", "touchdown.__main__"}, top
    assert {p.name for p in PACKAGE.iterdir() if p.is_dir() and p.name != "__pycache__"} == {
        *LAYERS, "data"}


def test_no_layer_imports_one_above_it():
    """The rule docs/architecture.md draws: imports point down (or within a folder) only, and
    no layer reaches back into the public face."""
    modules, edges = _modules(), []
    for name, path in modules.items():
        rank = _rank(name)
        if rank is None:
            continue
        for target in _imports(path):
            if target == "touchdown" or target.startswith("touchdown.") and target in modules:
                other = _rank(target)
                if other is None and target != "touchdown._version" or (other or 0) > rank:
                    edges.append(f"{name} -> {target}")
            if LAYERS[rank] == "physics" and target.split(".")[0] in NOT_IN_PHYSICS:
                edges.append(f"{name} -> {target}")
    assert not edges, edges
    assert len(modules) > 30  # not vacuous


@pytest.mark.parametrize("code, allowed", [
    ("import touchdown", ()),
    ("import touchdown; touchdown.InputError", ()),
    ("from touchdown.interfaces.cli import main; main(['--help'])", ()),
    ("from touchdown.interfaces.cli import main; main(['params'])", ("pandas", "pyarrow")),
    ("from touchdown.interfaces.cli import main; main(['aircraft'])", ("pandas", "pyarrow")),
])  # fmt: skip
def test_the_front_door_loads_nothing_heavy(code, allowed):
    """`import touchdown` and `touchdown --help` load no JAX, pandas or pyarrow, and the listing
    commands no JAX: each takes a fraction of a second or two (benchmarks/README.md, Start-up)."""
    script = f"""
import sys
try:
    {code}
except SystemExit:
    pass
heavy = [m for m in {HEAVY!r} if m in sys.modules and m not in {allowed!r}]
print("loaded:" + ",".join(sorted(heavy)))
"""
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.splitlines()[-1] == "loaded:", done.stdout[-300:]


#: the public names, each of which must keep importing and working
PUBLIC = (
    "aircraft_names", "EXTRA_METRICS", "METRICS", "REGISTRY", "SURFACES", "Config",
    "IgnoredInputWarning", "ImplausibleInputWarning", "InputError", "Params", "RunOptions",
    "Status", "__version__", "batched_kernel", "build_table", "calibrate", "design_prespin",
    "load_param_file", "load_spec", "min_prespin", "params_batch", "params_from_flat",
    "params_to_flat", "preset_names", "read_dataset", "read_history", "read_reference",
    "run_sweep", "simulate", "simulate_history", "simulate_rig", "simulate_scenario",
    "simulate_turbine", "size_turbine", "turbine_for_landing", "validate",
)  # fmt: skip


def test_the_public_face_exports_what_a_user_needs_and_no_knob():
    assert set(PUBLIC) <= set(td.__all__)
    for name in td.__all__:
        assert hasattr(td, name), name
    for needed in ("simulate", "min_prespin", "design_prespin", "RunOptions", "Status",
                   "calibrate", "run_sweep", "simulate_turbine", "InputError"):  # fmt: skip
        assert needed in td.__all__, needed
    # an XLA:CPU knob: touchdown.runtime's
    assert "compile_small_loops_whole" not in td.__all__
    assert [s.label for s in td.Status][:4] == ["ok", "unstable", "nan", "not_settled"]


def _tracked_files() -> list[Path]:
    try:
        names = subprocess.run(
            ["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True
        ).stdout.split()
    except (OSError, subprocess.CalledProcessError):  # not a git checkout: the source tree
        return [p for p in ROOT.rglob("*") if p.is_file() and ".git" not in p.parts]
    return [ROOT / name for name in names]


def test_nothing_in_the_tree_points_outside_it_or_keeps_a_run_history():
    """Users have the repository, not the developers' specification folder; history lives in
    git, not in file names or docs."""
    pattern = re.compile(r"MODEL\.md|\.\./shared|shared/[s]pec|[Ss]ession ?[0-9]+")
    hits = []
    for path in _tracked_files():
        if pattern.search(str(path.relative_to(ROOT))):
            hits.append(str(path.relative_to(ROOT)))
        if path.suffix in (".png", ".parquet") or not path.exists():
            continue
        for number, line in enumerate(path.read_text(errors="ignore").splitlines(), 1):
            if pattern.search(line):
                hits.append(f"{path.relative_to(ROOT)}:{number}: {line.strip()[:80]}")
    assert not hits, hits[:10]


@pytest.mark.slow
def test_a_fit_in_a_float32_session_leaves_the_session_float32(tmp_path):
    """The library never flips global JAX state: calibrate runs in float64 inside its own call,
    and the objective refuses without 64-bit JAX (a fresh interpreter, x64 off)."""
    script = """
import jax, touchdown as td
from touchdown.studies.calibrate import objective
small = {"numerics.n_theta": 32, "numerics.n_z": 8, "numerics.t_end": 0.1}
fit = td.calibrate(None, ["wear.archard_k"], metrics=["wear_g"], overrides=small, max_iter=1,
                   progress=None)
assert fit.values["wear.archard_k"] > 0
assert not jax.config.jax_enable_x64
try:
    objective(None, ["wear.archard_k"])
except td.InputError as err:
    assert "needs 64-bit JAX" in str(err)
else:
    raise AssertionError("objective ran in float32")
print("ok")
"""
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert done.returncode == 0 and done.stdout.strip() == "ok", done.stderr[-2000:]
