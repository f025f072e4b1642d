"""An ament_python-style install into a temporary prefix, as colcon performs it."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_install_into_prefix_has_executables_and_ament_marker(tmp_path):
    prefix = tmp_path / "prefix"
    subprocess.run(
        [sys.executable, "setup.py", "-q", "build", "--build-base", str(tmp_path / "build"),
         "egg_info", "--egg-base", str(tmp_path),
         "install", "--prefix", str(prefix), "--single-version-externally-managed",
         "--record", str(tmp_path / "record.txt")],
        cwd=ROOT, check=True, capture_output=True,
    )
    for exe in ("grasp_server", "fake_hardware", "armaware-client", "armaware-bench"):
        assert (prefix / "lib" / "armaware_ros" / exe).is_file(), exe
    assert (prefix / "share" / "ament_index" / "resource_index" / "packages" / "armaware_ros").is_file()
    assert (prefix / "share" / "armaware_ros" / "package.xml").is_file()
