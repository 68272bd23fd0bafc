"""Where the package finds its data files (``data/`` at the repository's root).

The data (environment files, fuzzy parameters, the paper's published numbers) lives in the
repository's top-level ``data/`` folder, next to the package, so the package is meant to be
used from a checkout (``make book`` installs it in editable mode). Set the environment
variable ``FORMATION_DATA`` to use a copy of that folder elsewhere.
"""

import os
import tomllib
from pathlib import Path


def data_path(*parts: str) -> Path:
    """Return the path of a data file or folder, checking that it exists.

    Parameters
    ----------
    *parts : str
        Path components under the data folder, e.g. ``("fuzzy", "paper_controllers.toml")``.

    Returns
    -------
    pathlib.Path
        The path.

    Raises
    ------
    FileNotFoundError
        If the data folder or the file is missing; the message says where it looked and how
        to point the package at a copy.

    Examples
    --------
    >>> data_path("environments").name
    'environments'
    """
    env = os.environ.get("FORMATION_DATA")
    root = Path(env) if env else Path(__file__).resolve().parents[1] / "data"
    path = root.joinpath(*parts)
    if not path.exists():
        raise FileNotFoundError(
            f"data file {path} not found; the package reads data/ from its repository "
            "checkout, or from the folder named by the FORMATION_DATA environment variable"
        )
    return path


def read_toml(path, what: str) -> tuple[Path, dict]:
    """Read a TOML file whose errors name it.

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    what : str
        What the file is, for the message ("sweep file").

    Returns
    -------
    path : pathlib.Path
        ``path`` as a Path.
    doc : dict
        The parsed document.

    Raises
    ------
    ValueError
        If the file cannot be read or is not valid TOML; the message starts with its path.
    """
    path = Path(path)
    try:
        with path.open("rb") as handle:
            return path, tomllib.load(handle)
    except OSError as err:
        raise ValueError(f"{path}: cannot read the {what}: {err.strerror}") from None
    except tomllib.TOMLDecodeError as err:
        raise ValueError(f"{path}: not valid TOML: {err}") from None
