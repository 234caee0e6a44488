"""The README's example runs as written (with a smaller budget)."""

from __future__ import annotations

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_example_runs(tmp_path, monkeypatch):
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    assert blocks, "the README has no Python example"
    example = blocks[0]
    assert "total_timesteps=60_000" in example and "n_episodes=100" in example
    example = example.replace("total_timesteps=60_000", "total_timesteps=300")
    example = example.replace("n_episodes=100", "n_episodes=2")
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile(example, str(README), "exec"), namespace)
    action = namespace["action"]
    assert namespace["agent"].num_timesteps == 300  # DQN's and SAC's turns end on the budget
    assert (tmp_path / "platform_dqn_sac.zip").exists()
    assert isinstance(action[0], int) and len(action[1]) == 3


def test_readme_starts_with_the_two_commands():
    text = README.read_text()
    first_block = re.search(r"```bash\n(.*?)```", text, flags=re.S).group(1)
    commands = [line.split("#")[0].strip() for line in first_block.splitlines()]
    assert commands == ["bash scripts/dev.sh main", "bash scripts/dev.sh test"]
    assert text.index("```bash") < text.index("```python")


def test_readme_links_point_to_files_in_the_repository():
    root = README.parent
    links = re.findall(r"\]\(([^)\s]+)\)", README.read_text())
    local = [link.split("#")[0] for link in links if "://" not in link]
    assert local, "the README links to nothing in the repository"
    missing = [link for link in local if not (root / link).exists()]
    assert not missing, f"README links to missing files: {missing}"
