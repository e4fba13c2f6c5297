"""Where the repository's shared files live, found from this package (no absolute paths)."""

from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent
REPO_ROOT = PACKAGE_DIR.parent.parent
CATKIN_SRC = REPO_ROOT / "catkin_ws" / "src"
DESCRIPTION_DIR = CATKIN_SRC / "fruitpack_description"
DESCRIPTION_CONFIG = DESCRIPTION_DIR / "config"
URDF_PATH = DESCRIPTION_DIR / "urdf" / "panda.urdf"
MODELS_DIR = REPO_ROOT / "models"
RESULTS_DIR = REPO_ROOT / "results"


def require(path: Path) -> Path:
    """Return ``path`` or fail with a message naming it (the package runs from the repo)."""
    if not path.exists():
        raise FileNotFoundError(
            f"{path} not found: fruitpack runs from a checkout of the repository "
            "(installed editable by `make setup`)"
        )
    return path
