"""The package installed as a user installs it (a wheel, not editable) runs from any folder: its
configs and experiment descriptions are package data, not files of the repository.

The wheel is built from a copy of what it packages (no build files land in the repository) and
installed without dependencies into a fresh virtual environment; that environment sees the
dependencies of the one running the tests through a ``.pth`` file, so nothing is downloaded
but the build backend, which pip caches.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
pytestmark = pytest.mark.slow


def _run(cmd: list[str], cwd: Path, timeout_s: float = 300.0) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "MPLBACKEND": "Agg", "COLUMNS": "200", "PIP_DISABLE_PIP_VERSION_CHECK": "1"}
    env.pop("PYTHONPATH", None)
    proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout_s)
    assert proc.returncode == 0, f"{' '.join(cmd)} exited {proc.returncode}\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    return proc


def _dependency_dirs() -> list[str]:
    """The folders the running interpreter imports third-party packages from."""
    own = {Path(sysconfig.get_paths()[k]).resolve() for k in ("purelib", "platlib")}
    return sorted({str(p) for p in own} | {p for p in sys.path if p.endswith(("site-packages", "dist-packages"))})


def test_wheel_install_evaluates_from_another_folder(tmp_path: Path) -> None:
    src = tmp_path / "src"
    src.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(REPO / name, src / name)
    shutil.copytree(REPO / "igtbench", src / "igtbench", ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet", "--wheel-dir", str(tmp_path / "dist"), str(src)],
         cwd=tmp_path)
    (wheel,) = (tmp_path / "dist").glob("igtbench-*.whl")

    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", str(venv)], cwd=tmp_path)
    python = venv / "bin" / "python"
    purelib = Path(_run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                        cwd=tmp_path).stdout.strip())
    # Appended after the environment's own site-packages, so its igtbench is the one imported.
    (purelib / "zz_test_dependencies.pth").write_text("\n".join(_dependency_dirs()) + "\n", encoding="utf-8")
    _run([str(python), "-m", "pip", "install", "--no-deps", "--no-index", "--quiet", str(wheel)], cwd=tmp_path)

    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    where = _run([str(python), "-c", "import igtbench; print(igtbench.__file__)"], cwd=elsewhere).stdout.strip()
    assert Path(where).resolve().is_relative_to(purelib.resolve()), where
    assert (purelib / "igtbench" / "py.typed").is_file()

    out = tmp_path / "out"
    _run([str(venv / "bin" / "igtbench"), "evaluate", "--count", "1", "--out", str(out)], cwd=elsewhere)
    for name in ("manifest.json", "metrics.csv", "table.md"):
        assert (out / name).is_file(), name
    assert len((out / "metrics.csv").read_text(encoding="utf-8").splitlines()) >= 3  # a header, a row per controller
    assert json.loads((out / "manifest.json").read_text(encoding="utf-8"))["command"].startswith("igtbench evaluate")
