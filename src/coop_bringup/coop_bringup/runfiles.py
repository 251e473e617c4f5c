"""Reading a run directory back (layout: :mod:`coop_bringup.trial`): ``run.json``, the nodes'
parameter files and stats files, the scene, and the robots' controller configurations rebuilt
from the exact parameters the run used (what the metrics and the offline replay need).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from coop_estimator.errors import ConfigurationError


@dataclass(frozen=True)
class RunFiles:
    """Paths of one run directory.

    Attributes:
        root: the run directory; the others are its files (see coop_bringup.trial).
    """

    root: Path

    @classmethod
    def of(cls, path: str | Path) -> "RunFiles":
        """The run directory of ``path``: the directory itself, or the run holding a bag directory.

        Raises:
            ConfigurationError: ``path`` is neither a run directory nor its ``bag``.
        """
        p = Path(path).resolve()
        if (p / "bag").is_dir() or (p / "run.json").is_file():
            return cls(p)
        if p.name == "bag" or (p / "metadata.yaml").is_file():
            meta = p / "metadata.yaml"
            params = "../params"
            if meta.is_file():
                custom = (yaml.safe_load(meta.read_text()) or {}).get("rosbag2_bagfile_information", {})
                params = (custom.get("custom_data") or {}).get("coop.params_dir", params)
            root = (p / params).resolve().parent
            if (root / "params").is_dir():
                return cls(root)
        raise ConfigurationError("run", str(path), "a run directory of coop-experiment (with bag/, params/ and "
                                 "run.json) or its bag directory")

    @property
    def bag(self) -> Path:
        return self.root / "bag"

    @property
    def params_dir(self) -> Path:
        return self.root / "params"

    @property
    def figures(self) -> Path:
        return self.root / "figures"

    def run_info(self) -> dict[str, Any]:
        """``run.json`` (case, mode, duration, metrics options, outcome)."""
        path = self.root / "run.json"
        if not path.is_file():
            raise ConfigurationError("run", str(self.root), "a run directory with run.json")
        return json.loads(path.read_text())

    def node_params(self, node: str) -> dict[str, Any]:
        """The ``ros__parameters`` of ``params/<node>.yaml``."""
        path = self.params_dir / f"{node}.yaml"
        if not path.is_file():
            raise ConfigurationError("params", str(path), f"the parameter file of node {node}")
        data = yaml.safe_load(path.read_text())
        try:
            (entry,) = data.values()
            return dict(entry["ros__parameters"])
        except (AttributeError, ValueError, KeyError, TypeError) as exc:
            raise ConfigurationError("params", str(path), "a ROS 2 parameter file of one node") from exc

    def stats(self, node: str) -> dict[str, Any] | None:
        """``stats/<node>.json`` or None when the node did not write one (killed)."""
        path = self.root / "stats" / f"{node}.json"
        return json.loads(path.read_text()) if path.is_file() else None

    def robot_ids(self) -> list[int]:
        ids = sorted(int(p.stem.split("_", 1)[1]) for p in self.params_dir.glob("robot_*.yaml"))
        if not ids:
            raise ConfigurationError("params", str(self.params_dir), "robot_<k>.yaml parameter files")
        return ids

    def robot_values(self, k: int) -> dict[str, Any]:
        """Robot k's parameter values exactly as its node read them: the declared defaults,
        overridden by the parameter file, each validated by its spec (``declare_and_read``)."""
        from coop_admittance.robot_params import SPECS

        given = self.node_params(f"robot_{k}")
        unknown = sorted(set(given) - {s.name for s in SPECS})
        if unknown:
            raise ConfigurationError(f"params/robot_{k}.yaml", unknown, "robot-node parameters")
        return {s.name: s.validate(given.get(s.name, s.default)) for s in SPECS
                if s.name in given or s.default is not None}

    def controller(self, k: int):
        """``(ControllerConfig, NodeOptions)`` of robot k, built from its parameter file."""
        from coop_admittance.robot_params import build

        return build(self.robot_values(k))
