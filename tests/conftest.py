"""The tests mirror the package's layout; helpers shared by several folders
(``tiny_scene``) live here, at the top of ``tests/``."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
