"""YAML files a user writes (sweep and search files, run configurations), read as one mapping.

A syntax error, text that is not UTF-8, or a top level that is not a mapping is a `FormatError` naming
the file and, for a syntax error, the line, instead of PyYAML's several lines citing `<unicode string>`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from dvo.errors import FormatError


def _syntax_error(path: Path, err: yaml.YAMLError) -> FormatError:
    if isinstance(err, yaml.MarkedYAMLError) and err.problem_mark is not None:
        mark = err.problem_mark
        context = f" ({err.context} from line {err.context_mark.line + 1})" if err.context and err.context_mark else ""
        return FormatError(path, f"invalid YAML at column {mark.column + 1}: {err.problem}{context}", mark.line + 1)
    return FormatError(path, f"invalid YAML: {str(err).splitlines()[0]}")


def read_mapping(path: str | Path) -> dict[str, Any]:
    """The mapping at the top level of the YAML file `path`; an empty file is `{}`.

    Raises:
        FormatError: the file is not UTF-8, not YAML, or holds something else than a mapping at the top.
        OSError: the file cannot be read (callers check that it exists).
    """
    path = Path(path)
    try:
        raw = yaml.safe_load(path.read_bytes().decode("utf-8"))
    except UnicodeDecodeError as err:
        raise FormatError(path, f"not UTF-8 text (byte {err.start})") from None
    except yaml.YAMLError as err:
        raise _syntax_error(path, err) from None
    if raw is None:
        return {}
    if not isinstance(raw, dict):
        raise FormatError(path, f"the top level must be a mapping of keys, not a {type(raw).__name__}")
    return raw
