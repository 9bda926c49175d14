"""cmake --install puts the package beside the library it records: importing
the installed copy finds that library with no environment variable."""
import os
import subprocess
import sys

import pytest


def test_installed_package_finds_its_library(tmp_path):
    build, cmake = os.environ.get("HF_BUILD_DIR"), os.environ.get("HF_CMAKE")
    if not build or not cmake:
        pytest.skip("HF_BUILD_DIR/HF_CMAKE not set (run through ctest)")
    prefix = tmp_path / "prefix"
    subprocess.run([cmake, "--install", build, "--prefix", os.fspath(prefix)], check=True,
                   capture_output=True)
    pkgs = [os.path.join(r, "hydrofiber") for r, dirs, _ in os.walk(prefix) if "hydrofiber" in dirs
            and r.endswith(("dist-packages", "site-packages"))]
    assert len(pkgs) == 1, pkgs
    site = os.path.dirname(pkgs[0])
    env = {k: v for k, v in os.environ.items() if k not in ("HYDROFIBER_LIBRARY", "PYTHONPATH",
                                                             "LD_LIBRARY_PATH", "PKG_CONFIG_PATH")}
    env["PYTHONPATH"] = site  # a temporary prefix is on no sys.path; /usr/local is (see README)
    code = ("import hydrofiber as hf, numpy as np; print(hf.library_path); print(hf.scenes_dir()); "
            "print(hf.Mobility('rp').matrix(np.zeros((1, 3)))[0, 0])")
    p = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True,
                       text=True)
    assert p.returncode == 0, p.stderr
    lib, scenes, m00 = p.stdout.split("\n")[:3]
    assert lib.startswith(os.fspath(prefix)) and os.path.exists(lib)
    assert scenes.startswith(os.fspath(prefix)) and os.path.exists(os.path.join(scenes, "S1.scene"))
    assert float(m00) > 0
    # the explicit variable wins, and a wrong one is an ImportError that says what was tried
    env["HYDROFIBER_LIBRARY"] = os.fspath(tmp_path / "nope.so")
    p = subprocess.run([sys.executable, "-c", "import hydrofiber"], cwd=tmp_path, env=env,
                       capture_output=True, text=True)
    assert p.returncode != 0 and "HYDROFIBER_LIBRARY" in p.stderr and "nope.so" in p.stderr
