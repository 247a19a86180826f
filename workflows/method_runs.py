"""Estimators on workers: a method's config with the files it names, shipped with the tasks.

A job (the comparison, the coverage study) builds one :class:`ShippedSetup` per method on the
client (:meth:`ShippedSetup.make`: the config and the bytes of every file it names, from the
method's descriptor, :mod:`estimators.methods`); on a worker, :meth:`ShippedSetup.document`
writes those files once per machine and runs the method with a config that names the local
copies, so workers on other machines need none of the client's paths.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from estimators.base import EstimateDocument
from estimators.methods import method
from harness.cluster import ShippedFile, local_group, ship_together

#: Seconds between the samples of an estimate history a run document keeps.
HISTORY_STEP = 1.0


@dataclass(frozen=True)
class ShippedSetup:
    """One method's config and the files it names.

    Attributes
    ----------
    method : str
        The method's name.
    config : object
        Its config (the asset fields are replaced by local copies on the worker).
    files : tuple
        ``(config field, files, name)`` of each asset (:class:`estimators.methods.Asset`).
    """

    method: str
    config: Any
    files: tuple[tuple[str, tuple[ShippedFile, ...], str], ...] = ()

    @classmethod
    def make(cls, name: str, config: Any = None) -> "ShippedSetup":
        """The setup of method ``name`` with ``config`` (None: its defaults), on the client."""
        m = method(name)
        cfg = config if config is not None else m.config()
        return cls(name, cfg, tuple((a.field, ship_together(a.files), a.name)
                                    for a in m.asset_list(cfg)))

    def local_config(self) -> Any:
        """The config naming this machine's copies of the files."""
        return method(self.method).with_assets(
            self.config, {f: local_group(group) / name for f, group, name in self.files})

    def document(self, record: Any) -> EstimateDocument:
        """The method on ``record``, on this machine (:meth:`estimators.methods.Method.document`)."""
        return method(self.method).document(record, self.local_config(), HISTORY_STEP)


def estimate_one(name: str, record: Any, config: Any = None) -> dict[str, Any]:
    """Method ``name`` on ``record`` in this process, as a run document's JSON form
    (:class:`estimators.base.EstimateDocument`): ``{"ok": True, "mu_s", "mu_k", "omega_c",
    "intervals", "reasons", "runtime", "wall", "diagnostics"}`` or ``{"ok": False, "error",
    "error_type", "wall"}``."""
    return method(name).document(record, config, HISTORY_STEP).to_dict()


__all__ = ["HISTORY_STEP", "ShippedSetup", "estimate_one"]
