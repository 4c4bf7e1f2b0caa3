"""The README's two commands and scripts stay true."""
import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_has_the_two_commands():
    text = README.read_text()
    assert "pip install -e . && skfem-crbf paper --out report" in text
    assert "pip install -e '.[test]' && python -m pytest -q" in text


def test_readme_scripts_run(tmp_path, monkeypatch):
    # the scripts as printed, on coarser meshes and shorter runs
    monkeypatch.chdir(tmp_path)
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), re.S)
    assert len(blocks) >= 2
    for code in blocks:
        code = code.replace("n_elements=25", "n_elements=3").replace("t_end=2.0", "t_end=0.05")
        exec(compile(code, "README.md", "exec"), {})
    assert (tmp_path / "run" / "frames.pvd").exists()
