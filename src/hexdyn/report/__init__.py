"""Reports of a gait analysis: export (CSV, JSON, NPZ), tables and figures."""

from hexdyn.report.export import write_csv, write_json, write_npz

__all__ = ["write_csv", "write_json", "write_npz"]
