"""The README's Python snippet runs as written after `make demo` (its cohort folder)."""

import re
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_python_snippet_runs(demo_fit, tmp_path, monkeypatch, capsys):
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), re.S)
    assert len(blocks) == 1
    monkeypatch.chdir(tmp_path)
    (tmp_path / "demo-output").mkdir()
    (tmp_path / "demo-output" / "cohort").symlink_to(demo_fit / "cohort")
    exec(compile(blocks[0], str(README), "exec"), {})
    out = capsys.readouterr().out
    assert "0.600 Hz, 1.00 mm" in out  # the sinusoid it extracts: 0.6 Hz, unit amplitude
    assert (tmp_path / "my-fit" / "table.csv").is_file()
