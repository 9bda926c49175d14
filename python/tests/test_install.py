"""cmake --install puts the package beside the library it records: importing
the installed copy finds that library with no environment variable; a venv
install (pip) finds it through pkg-config or HYDROFIBER_LIBRARY."""
import os
import shutil
import subprocess
import sys

import pytest

import hydrofiber as hf

PYSRC = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CODE = ("import hydrofiber as hf, numpy as np; print(hf.library_path); print(hf.scenes_dir()); "
        "print(hf.Mobility('rp').matrix(np.zeros((1, 3)))[0, 0])")


@pytest.fixture(scope="module")
def prefix(tmp_path_factory):
    build, cmake = os.environ.get("HF_BUILD_DIR"), os.environ.get("HF_CMAKE")
    if not build or not cmake:
        pytest.skip("HF_BUILD_DIR/HF_CMAKE not set (run through ctest)")
    p = tmp_path_factory.mktemp("inst") / "prefix"
    subprocess.run([cmake, "--install", build, "--prefix", os.fspath(p)], check=True,
                   capture_output=True)
    return p


def clean_env(**extra):
    env = {k: v for k, v in os.environ.items()
           if k not in ("HYDROFIBER_LIBRARY", "PYTHONPATH", "LD_LIBRARY_PATH", "PKG_CONFIG_PATH")}
    env.update(extra)
    return env


def run_py(exe, env, cwd, code=CODE):
    return subprocess.run([exe, "-c", code], cwd=cwd, env=env, capture_output=True, text=True)


def test_installed_package_finds_its_library(prefix, tmp_path):
    pkgs = [os.path.join(r, "hydrofiber") for r, dirs, _ in os.walk(prefix) if "hydrofiber" in dirs
            and r.endswith(("dist-packages", "site-packages"))]
    assert len(pkgs) == 1, pkgs
    # a temporary prefix is on no sys.path (/usr/local's folder is: see the README)
    env = clean_env(PYTHONPATH=os.path.dirname(pkgs[0]))
    p = run_py(sys.executable, env, tmp_path)
    assert p.returncode == 0, p.stderr
    lib, scenes, m00 = p.stdout.split("\n")[:3]
    assert lib.startswith(os.fspath(prefix)) and os.path.exists(lib)
    assert scenes.startswith(os.fspath(prefix)) and os.path.exists(os.path.join(scenes, "S1.scene"))
    assert float(m00) > 0
    # the explicit variable wins, and a wrong one is an ImportError that says what was tried
    env["HYDROFIBER_LIBRARY"] = os.fspath(tmp_path / "nope.so")
    p = run_py(sys.executable, env, tmp_path, "import hydrofiber")
    assert p.returncode != 0 and "HYDROFIBER_LIBRARY" in p.stderr and "nope.so" in p.stderr


def test_pip_install_in_a_venv(prefix, tmp_path):
    try:
        import ensurepip  # noqa: F401  (Debian: python3-venv)
    except ImportError:
        pytest.skip("no ensurepip (Debian: apt-get install python3-venv)")
    if not shutil.which("pkg-config"):
        pytest.skip("no pkg-config")
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", os.fspath(venv)],
                   check=True, capture_output=True)
    src = tmp_path / "src"
    shutil.copytree(PYSRC, src, ignore=shutil.ignore_patterns("tests", "__pycache__", "build",
                                                               "*.egg-info"))
    pip = subprocess.run([os.fspath(venv / "bin" / "pip"), "install", "--no-build-isolation",
                          "--no-index", "--no-deps", os.fspath(src)], capture_output=True, text=True,
                         env=clean_env())
    assert pip.returncode == 0, pip.stdout + pip.stderr
    py = os.fspath(venv / "bin" / "python")
    libdir = subprocess.run(["pkg-config", "--variable=libdir", "hydrofiber"], capture_output=True,
                            text=True, env=clean_env(PKG_CONFIG_PATH=os.fspath(prefix / "lib" / "pkgconfig")))
    p = run_py(py, clean_env(PKG_CONFIG_PATH=os.fspath(prefix / "lib" / "pkgconfig")), tmp_path)
    assert p.returncode == 0, p.stderr + libdir.stdout
    assert p.stdout.split("\n")[0].startswith(os.fspath(prefix))
    p = run_py(py, clean_env(HYDROFIBER_LIBRARY=hf.library_path), tmp_path)
    assert p.returncode == 0 and p.stdout.split("\n")[0] == hf.library_path


def test_pyproject_version_is_the_library_version():
    text = open(os.path.join(PYSRC, "pyproject.toml")).read()
    line = next(l for l in text.splitlines() if l.startswith("version"))
    assert line.split('"')[1] == hf.__version__
