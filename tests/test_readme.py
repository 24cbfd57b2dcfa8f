"""The README's set-up commands and API tour stay true."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_readme_starts_with_the_two_setup_commands():
    text = (ROOT / "README.md").read_text()
    block = re.search(r"```sh\n(.*?)```", text, re.S).group(1).strip().splitlines()
    assert block == ["pip install . && pingrasp demo", 'pip install ".[test]" && pytest']
    assert "test_command='pip install \".[test]\" && pytest'" in (ROOT / ".ci/run").read_text()


def test_readme_api_tour_runs():
    text = (ROOT / "README.md").read_text()
    code = re.search(r"```python\n(.*?)```", text, re.S).group(1)
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)
    assert namespace["a"].is_stable
