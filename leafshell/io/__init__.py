"""Run output: the files of a run directory (config, path, summary, VTX), tables, a TOML writer."""

from .run_files import RunFiles, read_path
from .tables import write_csv
from .toml_write import dumps

__all__ = ["RunFiles", "read_path", "write_csv", "dumps"]
