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
            f"{path} not found: fruitpack runs from a checkout of the repository (installed editable by `make setup`)"
        )
    return path


# What is not code: the results an experiment writes and the Markdown that reports them. A table
# run over several sessions stays on one code version while its partial results are committed.
NOT_CODE = (":!results", ":!*.md")


def code_version() -> str:
    """The latest commit that changed code (anything but results/ and Markdown), with "+changes"
    when tracked code differs from the checkout ("unknown" outside a git checkout): results
    record the code they were measured on."""
    import subprocess

    try:
        head = subprocess.run(
            ["git", "-C", str(REPO_ROOT), "log", "-1", "--format=%h", "--", ".", *NOT_CODE],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(REPO_ROOT), "status", "--porcelain", "--untracked-files=no", "--", ".", *NOT_CODE],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return head + ("+changes" if dirty else "")
