"""The README's set-up commands and the scripts behind them (tools/setup.sh, tools/install-test-deps.sh, .ci/run).

A fresh Debian machine has ``python3`` only (no ``python``; pip refuses system installs; ``python3 -m
venv`` needs python3-venv).  These tests check the scripts' syntax and words, and run them against a
stand-in of such a machine: fake ``python3`` / ``dpkg`` / ``apt-get`` on a PATH with nothing else,
logging what the scripts ask for.  ``bash ../shared/tools/fresh-clone-check.sh`` runs the real thing.
"""

from __future__ import annotations

import re
import shutil
import subprocess

import pytest

from helpers import REPO

SCRIPTS = ["tools/setup.sh", "tools/install-test-deps.sh", ".ci/run"]
BASH = shutil.which("bash")
pytestmark = pytest.mark.skipif(BASH is None, reason="bash is not installed")


def readme_setup_commands() -> list[str]:
    """The first two fenced shell blocks after the Set-up heading (as ../shared/tools/fresh-clone-check.sh reads them)."""
    text = (REPO / "README.md").read_text()
    text = text[text.index("## Set-up"):]
    blocks = re.findall(r"```(?:sh|bash|console)?\n(.*?)```", text, re.S)[:2]
    return [" && ".join(line.strip() for line in b.strip().splitlines() if line.strip() and not line.startswith("#"))
            for b in blocks]


def code_lines(path: str) -> list[str]:
    return [line.split(" #")[0] for line in (REPO / path).read_text().splitlines() if not line.lstrip().startswith("#")]


@pytest.mark.parametrize("path", SCRIPTS)
def test_scripts_parse(path):
    proc = subprocess.run([BASH, "-n", str(REPO / path)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


@pytest.mark.parametrize("path", SCRIPTS)
def test_scripts_never_call_bare_python_or_pip(path):
    # `python` / `pip` only as .venv/bin/python (or python3 to make the venv); plain Debian has no `python`
    bad = [line for line in code_lines(path) if re.search(r"(?<![/\w.-])python(?![\w.-])", line)
           or re.search(r"(?<![/\w.-])pip3?(?![\w.-])", line.replace("-m pip", ""))
           or re.search(r"(?<![/\w])python3 -m pip", line)]
    assert not bad, bad


def test_readme_commands_use_the_venv_and_ci_runs_exactly_the_test_one():
    demo, tests = readme_setup_commands()
    assert demo == "bash tools/setup.sh && .venv/bin/animkit demo --out demo-out"
    assert tests == "bash tools/install-test-deps.sh && .venv/bin/python -m pytest"
    assert tests in code_lines(".ci/run")


FAKE_PYTHON3 = r"""#!{bash}
echo "python3 $*" >> "$LOG"
case "$*" in
  *version_info*) exit 0 ;;
  *ensurepip*) exit $NO_ENSUREPIP ;;
  *Python.h*) exit $NO_HEADERS ;;
  "-m venv --clear .venv")
    mkdir -p .venv/bin
    printf '#!{bash}\necho "venv $*" >> "$LOG"\n' > .venv/bin/python && chmod +x .venv/bin/python ;;
  *) exit 2 ;;
esac
"""


def fake_machine(tmp_path, *, debian_python: bool, cc: bool) -> tuple[dict[str, str], object]:
    """A repo copy with the scripts and a bin/ of stand-ins: python3 (Debian's when ``debian_python``:
    no ensurepip, no Python.h), dpkg (nothing installed), apt-get and npm (logged), cc if ``cc``."""
    root, bin_dir = tmp_path / "repo", tmp_path / "bin"
    (root / "tools").mkdir(parents=True)
    bin_dir.mkdir()
    for name in ("tools/setup.sh", "tools/install-test-deps.sh"):
        shutil.copy(REPO / name, root / name)
    log = tmp_path / "log.txt"
    stubs = {"python3": FAKE_PYTHON3, "dpkg": "#!{bash}\nexit 1\n",
             "apt-get": '#!{bash}\necho "apt-get $*" >> "$LOG"\n', "npm": '#!{bash}\necho "npm $*" >> "$LOG"\n',
             "sudo": '#!{bash}\nexec "$@"\n'}
    if cc:
        stubs["cc"] = "#!{bash}\n"
    for name, text in stubs.items():
        (bin_dir / name).write_text(text.replace("{bash}", BASH))
        (bin_dir / name).chmod(0o755)
    for tool in ("bash", "dirname", "id", "mkdir", "chmod"):
        (bin_dir / tool).symlink_to(shutil.which(tool))
    env = {"PATH": str(bin_dir), "LOG": str(log), "NO_ENSUREPIP": str(int(debian_python)),
           "NO_HEADERS": str(int(debian_python)), "HOME": str(tmp_path)}
    return env, root


def run_script(root, env, script: str) -> list[str]:
    proc = subprocess.run([BASH, script], cwd=root, env=env, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    log = root.parent / "log.txt"
    return log.read_text().splitlines() if log.exists() else []


def test_setup_on_plain_debian_installs_venv_headers_compiler_zlib_then_the_package(tmp_path):
    env, root = fake_machine(tmp_path, debian_python=True, cc=False)
    log = run_script(root, env, "tools/setup.sh")
    apt = [line for line in log if line.startswith("apt-get install")]
    assert apt == ["apt-get install -y -qq python3-venv python3-dev build-essential zlib1g-dev"]
    assert "python3 -m venv --clear .venv" in log
    assert log[-1] == 'venv -m pip install -q --disable-pip-version-check -e .[all]'


def test_setup_with_a_complete_python_installs_nothing_and_reuses_the_venv(tmp_path):
    env, root = fake_machine(tmp_path, debian_python=False, cc=True)
    run_script(root, env, "tools/setup.sh")
    log = run_script(root, env, "tools/setup.sh")  # the second run finds .venv working
    assert not [line for line in log if line.startswith("apt-get")]
    assert log.count("python3 -m venv --clear .venv") == 1
    assert log[-1] == 'venv -m pip install -q --disable-pip-version-check -e .[all]'


def test_install_test_deps_adds_the_test_packages_and_extras(tmp_path):
    env, root = fake_machine(tmp_path, debian_python=True, cc=True)
    (root / "tests" / "js").mkdir(parents=True)
    (root / "tests" / "js" / "package-lock.json").write_text("{}")
    log = run_script(root, env, "tools/install-test-deps.sh")
    apt = next(line for line in log if line.startswith("apt-get install")).split()[4:]
    assert apt == ["python3-venv", "python3-dev", "libegl1", "libegl-mesa0", "libgl1-mesa-dri", "libgl1", "libgles2",
                   "xvfb", "xauth", "assimp-utils", "chromium", "chromium-driver", "nodejs", "npm"]
    assert 'venv -m pip install -q --disable-pip-version-check -e .[all,test]' in log
    assert log[-1].startswith("npm ci --prefix tests/js")
