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


def test_limits_page_quotes_the_code():
    # docs/limits.md names each guard's constant and value: they must be the code's
    from skfem_crbf.forces.quadrature import MAX_RULE_POINTS
    from skfem_crbf.kinematics.checks import ELEMENT_BYTES
    from skfem_crbf.kinematics.rotations import EulerXYZ, RotationVector
    from skfem_crbf.solid.geometry import GRADING_RANGE
    from skfem_crbf.solvers.dynamic import STEP_LIMIT
    from skfem_crbf.solvers.monitors import ElementRotationMonitor
    from skfem_crbf.solvers.static import LIMIT_REACH, LIMIT_REACH_ABS
    import inspect
    text = (README.parent / "docs" / "limits.md").read_text()
    limit_deg = inspect.signature(ElementRotationMonitor).parameters["limit_deg"].default
    for quoted in (f"`ELEMENT_BYTES` = {ELEMENT_BYTES:g}", f"`STEP_LIMIT` = {STEP_LIMIT}",
                   f"`MAX_RULE_POINTS` = {MAX_RULE_POINTS}", f"`GRADING_RANGE` = ({GRADING_RANGE[0]:g}, "
                   f"{GRADING_RANGE[1]:g})", f"`singularity_threshold` = {EulerXYZ.singularity_threshold} of `EulerXYZ`",
                   f"`singularity_threshold` = {RotationVector.singularity_threshold} of `RotationVector`",
                   f"`limit_deg` = {limit_deg} of `ElementRotationMonitor`",
                   f"`LIMIT_REACH` = {LIMIT_REACH:g}", f"`LIMIT_REACH_ABS` = {LIMIT_REACH_ABS:g}"):
        assert quoted in text, quoted
