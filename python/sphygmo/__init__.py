"""sphygmo: a one-dimensional model of the human arterial circulation (Ozawa, MIT 1996), its waveform analysis and
its parameter estimation, from Python.

Units are clinical at this edge, as in the ``sphygmo`` command-line tool: pressure in mmHg, volume in ml, flow in
ml/s, cardiac output in L/min, heart rate in bpm, resistance in PRU (mmHg·s/ml), elastance in mmHg/ml, time in s,
lengths in cm, velocities in cm/s.

>>> import sphygmo
>>> net = sphygmo.Network.standard()
>>> run = net.simulate(hr=72)                     # doctest: +SKIP
>>> run.summary["cardiac_output_l_min"]           # doctest: +SKIP
6.07...
>>> run.pressure("radial")                        # numpy array, mmHg, every 1 ms   # doctest: +SKIP

The package is a thin binding of the Rust library (``sphygmo._native``); every error is a Python exception of
:mod:`sphygmo.errors` carrying the library's message.
"""

from __future__ import annotations

import json
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from . import _native, analysis, errors
from .errors import (
    AnalysisError,
    ConfigError,
    EstimationError,
    LibraryError,
    NetworkError,
    ParameterError,
    SolverError,
    SphygmoError,
)
from .library import Library, estimate

__version__ = _native.__version__

__all__ = [
    "Network",
    "Result",
    "Library",
    "estimate",
    "analysis",
    "errors",
    "SphygmoError",
    "NetworkError",
    "ParameterError",
    "ConfigError",
    "AnalysisError",
    "SolverError",
    "LibraryError",
    "EstimationError",
    "parameters",
]


def parameters() -> List[Dict[str, Any]]:
    """The settable parameters, the 27 of the thesis's Table 4.1: number, name, unit ("" if dimensionless), min, max
    and meaning (Table 4.1's ranges in clinical units)."""
    return [
        {"number": k, "name": n, "unit": u, "min": lo, "max": hi, "meaning": m}
        for (k, n, u, lo, hi, m) in _native.parameter_limits()
    ]


class Network:
    """A validated arterial network: segments, junctions, terminals, heart and lumped loop, with derived quantities.

    Build one with :meth:`standard`, :meth:`from_toml` or :meth:`from_openbf`; run it with :meth:`simulate`.
    """

    __slots__ = ("_native",)

    def __init__(self, native: "_native.Network") -> None:
        if not isinstance(native, _native.Network):
            raise TypeError("use Network.standard(), Network.from_toml(text) or Network.from_openbf(path)")
        self._native = native

    @classmethod
    def standard(cls) -> "Network":
        """The thesis's 28-segment standard case (embedded)."""
        return cls(_native.Network.standard())

    @classmethod
    def from_toml(cls, text: "str | bytes") -> "Network":
        """A network from a TOML description (``sphygmo network export`` prints a complete example), as text or as
        a file's bytes.

        Raises :class:`NetworkError` naming every problem (element and field) if it does not parse or validate.
        """
        if isinstance(text, (bytes, bytearray)):
            return cls(_native.Network.from_toml_bytes(bytes(text)))
        if not isinstance(text, str):
            raise TypeError(f"from_toml takes the description's text (str or bytes), not {type(text).__name__}")
        return cls(_native.Network.from_toml(text))

    @classmethod
    def from_openbf(cls, path: "str | Any", inlet: "Optional[str | Any]" = None) -> "Network":
        """A network converted from an openBF configuration (YAML, SI units) and its inlet file (t s, Q m³/s; by
        default the ``inlet_file`` the configuration names, beside it), as ``sphygmo import openbf`` converts it."""
        return cls(_native.Network.from_openbf(str(path), None if inlet is None else str(inlet)))

    @property
    def name(self) -> str:
        """The description's name."""
        return self._native.name

    @property
    def sites(self) -> List[str]:
        """The named measurement sites, in the description's order."""
        return list(self._native.sites)

    @property
    def content_hash(self) -> str:
        """The content hash a library records (comments and spacing of the TOML do not count)."""
        return self._native.content_hash

    @property
    def nodes(self) -> int:
        """Grid nodes of the distributed model."""
        return self._native.nodes

    @property
    def peripheral_resistance_pru(self) -> float:
        """Total peripheral resistance (PRU = mmHg·s/ml)."""
        return self._native.peripheral_resistance_pru

    def to_toml(self) -> str:
        """The description as TOML."""
        return self._native.to_toml()

    def nominal_parameters(self) -> Dict[str, float]:
        """Every settable parameter's nominal value for this network, in its clinical unit."""
        return {row[0]: row[2] for row in self._native.parameter_table()}

    def simulate(
        self,
        *,
        friction: Optional[str] = None,
        wall: Optional[str] = None,
        beats: int = 40,
        tolerance: float = 0.005,
        cfl: float = 0.9,
        reduced: bool = False,
        probes: Sequence[Tuple[int, float]] = (),
        allow_unconverged: bool = False,
        **parameters: float,
    ) -> "Result":
        """Run the model to its periodic steady state and record one steady beat, as ``sphygmo simulate``.

        Parameters (keywords, clinical units; :func:`sphygmo.parameters` lists all 27 of the thesis's Table 4.1 with
        their units and ranges): ``hr`` (bpm), ``elv_max``/``elv_min``/``rv_emax``/``rv_emin`` (mmHg/ml),
        ``lv_v0``/``rv_v0`` (ml), ``sigma`` (s/ml), ``omega`` (% of the cycle), ``pth``/``pv`` (mmHg), ``c_sinus``/
        ``c_v``/``c_pa``/``c_pv`` (ml/mmHg), ``r_v``/``r_ro``/``r_pa``/``r_pv`` (PRU), ``creep_amplitude``,
        ``viscosity`` (cP), ``length_scale``/``stiffness_scale``/``svr_scale``/``splanchnic_scale`` (×), ``tau_wk``
        (s), ``kc``, and ``svr`` (PRU, absolute: the network's peripheral resistance scaled to it). With ``reduced=True`` (Section 4.3's reduced model: no venous-pulmonary loop, the ventricle
        filled to EDV each beat) also ``edv`` (ml, default 130) and ``cvp`` (mmHg).

        Options: ``friction`` ``"poiseuille"`` or ``"zielke"`` and ``wall`` ``"elastic"`` or ``"viscoelastic"``
        (default: the description's ``[physics]``, else Zielke and viscoelastic); ``beats``: most beats to run;
        ``tolerance``: the steady state's RMS beat-to-beat change of the root pressure as a fraction of pulse
        pressure; ``cfl``: fraction of the Courant limit; ``probes``: extra recording points (segment id, fraction
        0–1 along it). The GIL is released while the model runs.

        Raises :class:`ParameterError` (unknown name, value out of range), :class:`ConfigError` (options),
        :class:`SolverError` (divergence, an implausible result, or no steady state within ``beats`` unless
        ``allow_unconverged``).
        """
        values: List[Tuple[str, float]] = []
        for name, value in parameters.items():
            try:
                values.append((name, float(value)))
            except (TypeError, ValueError):
                raise ParameterError(f"parameter `{name}`: {value!r} is not a number") from None
        probe_list = []
        for p in probes:
            try:
                seg, frac = p
                probe_list.append((int(seg), float(frac)))
            except (TypeError, ValueError):
                raise ConfigError(f"probe {p!r} is not (segment id, fraction)") from None
        summary, waves = self._native.simulate(
            values,
            friction=friction,
            wall=wall,
            beats=int(beats),
            tolerance=float(tolerance),
            cfl=float(cfl),
            reduced=bool(reduced),
            probes=probe_list,
            allow_unconverged=bool(allow_unconverged),
        )
        return Result(json.loads(summary), waves)

    def __repr__(self) -> str:
        return repr(self._native)


class Result:
    """One steady beat of a run and its summary.

    ``summary`` has the keys of the CLI's ``summary.json`` (``heart_rate_bpm``, ``cardiac_output_l_min``,
    ``stroke_volume_ml``, ``sites`` with ``systolic_mmhg``..., ``parameters``...). Waveforms are numpy arrays sampled
    every 1 ms from the start of systole: :attr:`time_s`, :meth:`pressure` (mmHg), :meth:`velocity` (cm/s),
    :meth:`flow` (ml/s, through one vessel) per site or probe, and the left ventricle's :attr:`lv_pressure_mmhg`,
    :attr:`lv_volume_ml`, :attr:`aortic_valve_flow_ml_s`.
    """

    def __init__(self, summary: Dict[str, Any], waves: Mapping[str, Any]) -> None:
        self.summary: Dict[str, Any] = summary
        self.period_s: float = float(waves["period_s"])
        self.time_s: np.ndarray = waves["time_s"]
        self._traces: Dict[str, Tuple[np.ndarray, np.ndarray, np.ndarray]] = {
            name: (p, u, q) for (name, p, u, q) in waves["traces"]
        }
        self.lv_pressure_mmhg: np.ndarray = waves["lv_pressure_mmhg"]
        self.lv_volume_ml: np.ndarray = waves["lv_volume_ml"]
        self.aortic_valve_flow_ml_s: np.ndarray = waves["aortic_valve_flow_ml_s"]
        self.venous_pressure_mmhg: np.ndarray = waves["venous_pressure_mmhg"]

    @property
    def sites(self) -> List[str]:
        """The sites and probes recorded, in order."""
        return list(self._traces)

    @property
    def converged(self) -> bool:
        return bool(self.summary["converged"])

    @property
    def sample_interval_s(self) -> float:
        return float(self.time_s[1] - self.time_s[0]) if len(self.time_s) > 1 else float("nan")

    def _trace(self, site: str) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        try:
            return self._traces[site]
        except KeyError:
            raise KeyError(f"no site or probe {site!r}; recorded: {', '.join(self._traces)}") from None

    def pressure(self, site: str) -> np.ndarray:
        """Pressure at a site (mmHg)."""
        return self._trace(site)[0]

    def velocity(self, site: str) -> np.ndarray:
        """Mean velocity at a site (cm/s)."""
        return self._trace(site)[1]

    def flow(self, site: str) -> np.ndarray:
        """Flow at a site (ml/s, through one vessel)."""
        return self._trace(site)[2]

    def columns(self) -> Dict[str, np.ndarray]:
        """The waveforms under the column names of the CLI's ``waveforms.csv``."""
        cols: Dict[str, np.ndarray] = {"time_s": self.time_s}
        for name, (p, u, q) in self._traces.items():
            c = _native.column_prefix(name)
            cols[f"{c}_pressure_mmhg"] = p
            cols[f"{c}_velocity_cm_s"] = u
            cols[f"{c}_flow_ml_s"] = q
        cols["lv_pressure_mmhg"] = self.lv_pressure_mmhg
        cols["lv_volume_ml"] = self.lv_volume_ml
        cols["aortic_valve_flow_ml_s"] = self.aortic_valve_flow_ml_s
        return cols

    def to_pandas(self) -> Any:
        """The waveforms as a ``pandas.DataFrame`` with the columns of ``waveforms.csv`` (needs pandas)."""
        try:
            import pandas as pd
        except ImportError:  # pragma: no cover - depends on the environment
            raise ImportError("Result.to_pandas() needs pandas: pip install pandas") from None
        return pd.DataFrame(self.columns())

    def __repr__(self) -> str:
        s = self.summary
        return (
            f"Result({'steady' if s['converged'] else 'NOT CONVERGED'} after {s['beats']} beats: "
            f"HR {s['heart_rate_bpm']:.1f} bpm, CO {s['cardiac_output_l_min']:.2f} L/min, "
            f"sites {', '.join(self._traces)})"
        )

