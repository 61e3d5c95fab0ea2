"""Run output: TOML writer, and the files of a run directory (config, path, summary, VTX)."""

from .run_files import RunFiles, read_path
from .toml_write import dumps

__all__ = ["RunFiles", "read_path", "dumps"]
