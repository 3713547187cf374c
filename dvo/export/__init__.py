"""Deployable programs of the streaming network: `dvo export` writes them (`dvo.export.checkpoint`), `run_exported`
runs them with numpy and onnxruntime or torch alone (docs/prediction.md, "Exporting")."""

from dvo.export.metadata import ExportMetadata
from dvo.export.runtime import ExportedProgram, ExportedStream, load_exported, run_exported

__all__ = ["ExportMetadata", "ExportedProgram", "ExportedStream", "load_exported", "run_exported"]
