"""Every scalar or array value of two example scenes replaced by wrong types, extremes, NaN and
infinity: `build --dry-run` must either accept the scene (exit 0) or refuse it with exit 2
and a message naming the file — never crash, hang or report an internal error (slow: a few
hundred runs)."""
import re

import pytest

from conftest import ROOT, run

MUTANTS = ['"text"', "-1e9", "1e12", "nan", "inf", "[1, 2]"]
LINE = re.compile(r"^(\s*[A-Za-z_]\w*\s*=\s*)(.+?)(\s*#.*)?$")


def mutations(text):
    lines = text.splitlines()
    for n, line in enumerate(lines):
        m = LINE.match(line)
        if not m or m.group(2).startswith("[["):
            continue
        for mutant in MUTANTS:
            out = list(lines)
            out[n] = m.group(1) + mutant
            yield f"line {n + 1} = {mutant}", "\n".join(out) + "\n"


@pytest.mark.slow
@pytest.mark.parametrize("scene", ["cumulus_study.toml", "procedural.toml"])
def test_mutated_scenes_exit_0_or_2_with_a_message(tmp_path, scene):
    text = (ROOT / "scenes" / scene).read_text()
    path = tmp_path / scene
    count = 0
    for what, mutated in mutations(text):
        path.write_text(mutated)
        proc = run("build", path, "--out", tmp_path / "out", "--dry-run")
        count += 1
        assert proc.returncode in (0, 2), f"{what}: exit {proc.returncode}\n{proc.stderr[-1500:]}"
        if proc.returncode == 2:
            assert str(path) in proc.stderr and "internal error" not in proc.stderr, f"{what}: {proc.stderr}"
        assert not (tmp_path / "out").exists()
    assert count > 150
