"""Where the repository's scenario and config files are."""

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
CONFIGS = ROOT / "configs"
