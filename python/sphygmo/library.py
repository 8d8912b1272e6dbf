"""Libraries of runs (Section 4.4) and the estimate of a pulse's six parameters from one (Section 4.5.3).

A library is a folder, the same the CLI's ``sphygmo library build`` writes and reads, by the same code
(``sphygmo_store``): ``library.json`` (the header), ``runs/point-IIII.json`` (one finished run each, every file
written whole), ``library.parquet`` (the runs as a table: one row per point and site, the six parameters, the
features and the beat as a list column), and ``.lock`` while a build holds it. A library built here can be shown,
resumed, merged and estimated from by the CLI, and back. A build screens the parameter space in the reduced lumped
model, then runs the reduced distributed model at every kept point:

- without ``client``: in this process, ``threads`` runs at a time (the CLI's build);
- with ``client`` (a ``dask.distributed.Client``, of a ``LocalCluster`` or of a ``dask_jobqueue.SLURMCluster``):
  the plan and the folder stay in this process; the network and header are scattered to the workers once,
  ``client.map`` runs each pending point on a worker, and each run is written here as it completes
  (``as_completed``), so an interrupted build resumes where it stopped, as the CLI's does.

``shard=(K, N)`` builds only shard K of N (strided: points K−1, K−1+N, ...) into its own folder, e.g. one per task
of a Slurm array job; :meth:`Library.merge` makes the whole library of the shard folders, identical to an unsharded
build.
"""

from __future__ import annotations

import json
import os
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple


from . import _native
from .errors import ConfigError

__all__ = ["Library", "estimate"]


def _run_point(network_json: str, header_json: str, point_json: str) -> str:
    """One library run on a Dask worker (module-level, so workers import it rather than unpickle a closure)."""
    from sphygmo import _native as native

    return native.library_run_point(network_json, header_json, point_json)


def _pair(name: str, value: Any) -> Tuple[float, float]:
    try:
        lo, hi = value
        return float(lo), float(hi)
    except (TypeError, ValueError):
        raise ConfigError(f"{name} must be (min, max), got {value!r}") from None


class Library:
    """A library folder: its header (``header``: network, physics, sites, space, screening, points) and its runs.

    Build one with :meth:`build`, read one with :meth:`open`.
    """

    def __init__(self, path: "str | os.PathLike[str]", header: Dict[str, Any], runs: List[Dict[str, Any]],
                 completeness: Dict[str, int], warnings: Sequence[str] = ()) -> None:
        self.path = os.fspath(path)
        self.header: Dict[str, Any] = header
        self.runs: List[Dict[str, Any]] = runs
        self._completeness = completeness
        self.warnings: List[str] = list(warnings)

    # -- building ------------------------------------------------------------------------------------------------

    @classmethod
    def build(
        cls,
        out: "str | os.PathLike[str]",
        *,
        network: Any = None,
        space: str = "physiological",
        grid: int = 4,
        map_range: Optional[Tuple[float, float]] = None,
        co_range: Optional[Tuple[float, float]] = None,
        axes: Optional[Mapping[str, Tuple[float, float]]] = None,
        friction: Optional[str] = None,
        wall: Optional[str] = None,
        tolerance: float = 0.001,
        beats: int = 40,
        cfl: float = 0.9,
        threads: int = 1,
        limit: Optional[int] = None,
        shard: "Optional[Tuple[int, int] | str]" = None,
        client: Any = None,
    ) -> "Library":
        """Build (or resume) the library in folder ``out``, as ``sphygmo library build --out OUT``.

        ``network``: a :class:`sphygmo.Network` (default the standard case). The space: ``grid`` points per axis
        over the ranges of the preset ``space`` (``"physiological"``, the default: EDV 50–200 ml, CVP 0–20 mmHg,
        SVR 0.5–2.5 PRU, MAP 50–140 mmHg, CO 2.5–9 L/min, HR, E_lv,max and Ω as the thesis's; or ``"thesis"``,
        Section 4.4 exactly: MAP 50–90 mmHg, CO 50–110 ml/s), each axis overridable by ``axes={"hr": (min, max), "elv_max": ..., "edv": ..., "omega": ..., "cvp":
        ..., "svr": ...}`` in clinical units (bpm, mmHg/ml, ml, % of the cycle, mmHg, PRU), as ``sphygmo space
        --axis`` takes them (the column names ``hr_bpm``, ``elv_max_mmhg_ml``, ``edv_ml``, ``omega_percent``,
        ``cvp_mmhg``, ``svr_pru`` too, and the old ``elv_max_dyn_cm5`` in dyn/cm⁵); the screening keeps points
        whose lumped MAP lies in ``map_range`` (mmHg) and cardiac output in ``co_range`` (ml/s), the preset's when
        not given. Physics: ``friction``
        (``"poiseuille"``/``"zielke"``), ``wall`` (``"elastic"``/``"viscoelastic"``), ``tolerance`` (the steady
        state, a fraction of pulse pressure), ``beats`` (most per run), ``cfl``. ``limit``: run at most that many of
        the points not yet run (a later build runs the rest). ``shard=(K, N)``: only shard K of N (1-based) into
        this folder. ``threads``: runs at a time in this process (and for the screening). ``client``: a
        ``dask.distributed.Client`` to run the points on its workers instead. The folder is locked while the
        build runs (a second build into it is refused); ``library.parquet`` is written when it finishes.

        Raises :class:`ConfigError` for bad options and :class:`LibraryError` when the folder holds another
        library (the message names the first difference) or cannot be written.
        """
        from . import Network

        net = Network.standard() if network is None else network
        if not isinstance(net, Network):
            raise ConfigError(f"network must be a sphygmo.Network, not {type(net).__name__}")
        axis_list = [(str(k), *_pair(f"axes[{k!r}]", v)) for k, v in (axes or {}).items()]
        if limit is not None and (not isinstance(limit, int) or limit < 0):
            raise ConfigError(f"limit must be a whole number >= 0, got {limit!r}")
        shard_text = _shard(shard)
        locked, warnings = _native.library_lock(os.fspath(out))
        try:
            header_json = _native.library_plan(
                net._native,
                space=str(space),
                grid=int(grid),
                map_range=None if map_range is None else _pair("map_range", map_range),
                co_range=None if co_range is None else _pair("co_range", co_range),
                axes=axis_list,
                friction=friction,
                wall=wall,
                tolerance=float(tolerance),
                beats=int(beats),
                cfl=float(cfl),
                threads=int(threads),
            )
            folder, todo_json, more = locked.begin(header_json, shard_text)
        finally:
            locked.release()
        warnings = list(warnings) + list(more)
        todo: List[Dict[str, Any]] = json.loads(todo_json)
        if limit is not None:
            todo = todo[:limit]
        try:
            if client is None:
                folder.build_native(net._native, json.dumps(todo), int(threads))
            else:
                _build_on_dask(client, folder, net, todo)
            folder.finish()
        except BaseException:
            folder.abandon()
            raise
        lib = cls.open(out)
        lib.warnings = list(warnings) + lib.warnings
        return lib

    # -- reading -------------------------------------------------------------------------------------------------

    @classmethod
    def open(cls, path: "str | os.PathLike[str]") -> "Library":
        """Read a library folder. Run files that are not whole runs of their point are left out, each named in
        :attr:`warnings`; a header that cannot be read raises :class:`LibraryError` naming the file."""
        header_json, runs_json, completeness, warnings = _native.library_open(os.fspath(path))
        return cls(path, json.loads(header_json), json.loads(runs_json), json.loads(completeness), warnings)

    @classmethod
    def merge(cls, out: "str | os.PathLike[str]", shards: Sequence["str | os.PathLike[str] | Library"]) -> "Library":
        """Merge library folders (the shards of one library) into a new whole library at ``out``, as ``sphygmo
        library merge``: their headers must agree but for the shard and their points must not overlap; run files
        are copied byte for byte, and ``library.json`` is the one an unsharded build writes. Points no shard has
        run are missing (named in :attr:`warnings`); a build into ``out`` with the library's options runs them."""
        dirs = [s.path if isinstance(s, Library) else os.fspath(s) for s in shards]
        warnings = _native.library_merge(os.fspath(out), dirs)
        lib = cls.open(out)
        lib.warnings = list(warnings) + lib.warnings
        return lib

    @property
    def sites(self) -> List[str]:
        return list(self.header["sites"])

    @property
    def points(self) -> List[Dict[str, Any]]:
        """The header's points as stored (``library.json``, the space's internal units): ``{"index": grid index,
        "point": {hr_bpm, elv_max_dyn_cm5 (dyn/cm⁵), edv_ml, omega (a fraction of the cycle), cvp_mmhg, svr_pru}}``;
        :meth:`to_pandas` has them in clinical units (``elv_max_mmhg_ml``, ``omega_percent``)."""
        return list(self.header["points"])

    @property
    def shard(self) -> Optional[Tuple[int, int]]:
        """(K, N) for a shard's folder, ``None`` for a whole library."""
        s = self.header.get("shard")
        return None if s is None else (int(s["index"]), int(s["count"]))

    def completeness(self) -> Dict[str, int]:
        """``expected``, ``usable`` (converged), ``not_converged``, ``failed``, ``rejected`` and ``missing`` runs
        (of this folder's points: a shard's own)."""
        return dict(self._completeness)

    @property
    def table_path(self) -> str:
        """``library.parquet``: one row per run and site (readable by pandas, polars or pyarrow without sphygmo)."""
        return os.path.join(self.path, "library.parquet")

    def table_status(self) -> str:
        """``"current"`` if ``library.parquet`` was made from the folder's header and run files as they are, else
        ``"absent"``, ``"stale"`` or ``"unreadable: why"``."""
        return _native.library_table_status(self.path)

    def to_pandas(self) -> Any:
        """``library.parquet`` as a ``pandas.DataFrame`` (needs pandas and pyarrow): columns ``point``, the six
        parameters (``hr_bpm``, ``elv_max_dyn_cm5``, ``elv_max_mmhg_ml``, ``edv_ml``, ``omega_percent``,
        ``cvp_mmhg``, ``svr_pru``), ``converged``, ``site``, the features with their units (``mean_mmhg``, ...,
        ``time_to_notch_s``), ``features_error``, ``failure``, ``sample_interval_s``, ``pressure_mmhg`` (the beat, a
        list)."""
        import pandas as pd

        return pd.read_parquet(self.table_path)

    def run(self, index: int) -> Dict[str, Any]:
        """The run of grid point ``index`` (as its ``runs/point-IIII.json`` has it)."""
        for r in self.runs:
            if r["index"] == index:
                return r
        raise KeyError(f"no run of grid point {index} in {self.path}")

    def features(self, site: str) -> Any:
        """One row per converged run: the point's six parameters and the pulse features at ``site``, as a
        ``pandas.DataFrame`` (needs pandas)."""
        import pandas as pd

        rows = []
        for r in self.runs:
            o = r["outcome"]
            if o.get("status") != "ran" or not o.get("converged"):
                continue
            for s in o["sites"]:
                if s["site"] == site and "Ok" in s["features"]:
                    rows.append({"index": r["index"], **r["point"], **s["features"]["Ok"]})
        return pd.DataFrame(rows)

    def __len__(self) -> int:
        return len(self.runs)

    def __repr__(self) -> str:
        return f"Library({self.path!r}: {len(self.runs)} of {len(self.header['points'])} points run, network {self.header['network']!r})"


def _shard(shard: Any) -> Optional[str]:
    if shard is None:
        return None
    if isinstance(shard, str):
        return shard
    try:
        k, n = shard
        return f"{int(k)}/{int(n)}"
    except (TypeError, ValueError):
        raise ConfigError(f"shard must be (K, N) or \"K/N\", got {shard!r}") from None


def _build_on_dask(client: Any, folder: Any, net: Any, todo: List[Dict[str, Any]]) -> None:
    """Map the pending points over the client's workers; write each run here as it completes."""
    from dask.distributed import as_completed

    if not todo:
        return
    network_json = net._native.to_json()
    header_json = folder.header_json()
    net_future, header_future = client.scatter([network_json, header_json], broadcast=True)
    futures = client.map(
        _run_point,
        [net_future] * len(todo),
        [header_future] * len(todo),
        [json.dumps(p) for p in todo],
        key=[f"sphygmo-library-point-{p['index']}-{net.content_hash[-16:]}" for p in todo],
        pure=False,
    )
    try:
        for future in as_completed(futures):
            folder.write_run(future.result())
    finally:
        for f in futures:
            f.cancel()


def estimate(
    library: "Library | str | os.PathLike[str]",
    pressure: Any,
    dt: Optional[float] = None,
    *,
    time: Any = None,
    site: str = "radial",
    fix: Optional[Mapping[str, float]] = None,
    features: Optional[Sequence[str]] = None,
    starts: int = 6,
    wave_speed_cm_s: Optional[float] = None,
    height_cm: Optional[float] = None,
    network: Any = None,
    free_hr: bool = False,
    check: bool = True,
    intervals: bool = True,
) -> Dict[str, Any]:
    """The six parameters of a measured pressure pulse (mmHg, sampled every ``dt`` s or at ``time``), as
    ``sphygmo estimate --json``: HR (bpm), Elv,max (mmHg/ml), EDV (ml), Ω (% of the cycle), CVP (mmHg),
    SVR (PRU), minimizing the relative feature misfit (5.1) between the pulse's features (averaged over its beats)
    and the library's Shepard surrogates at ``site``.

    ``fix={"cvp": 5, "hr": 72}`` holds parameters at known values, in the same units (``omega`` in %; the names
    of ``sphygmo estimate --fix``); ``features`` chooses the features (default the
    thesis's six); ``wave_speed_cm_s`` and ``height_cm`` non-dimensionalize by (4.3.1)–(4.3.5). ``network`` must
    be the library's (default the standard case). The heart rate is fixed at 60 / the measured mean beat period
    (``hr_from_period``) when the library's range holds it, unless ``free_hr`` (or ``fix`` gives it). ``check``
    re-runs the library's model at the estimate (one run) and compares its features with the measured ones
    (``check``: ``{features: [{name, measured, resimulated, relative}], rms, surrogate_rms}``). Returns
    ``parameters`` (each ``{value, unit, fixed}``), ``features`` (measured and surrogate), ``misfit``,
    ``library_runs``, ``hr_from_period``, ``check`` and ``warnings`` (``{kind, message}``). ``intervals`` samples
    the posterior over the surrogates (issue #16), with the library's calibrated model discrepancy
    (``sphygmo library calibrate``) where there is one: each free parameter then also has ``median``, ``lo90``,
    ``hi90`` (its 90 % credible interval, same unit) and ``verdict`` (``determined``, ``weakly_determined``,
    ``not_determined``), and ``posterior`` holds the correlation matrix, the trade-offs and the sampler's
    diagnostics.
    """
    from . import Network
    from .analysis import _dt, _signal

    path = library.path if isinstance(library, Library) else os.fspath(library)
    net = Network.standard() if network is None else network
    p = _signal(pressure, "pressure")
    fixed = [(str(k), float(v)) for k, v in (fix or {}).items()]
    out = _native.estimate_from(
        path,
        net._native,
        p,
        _dt(dt, time),
        site=site,
        fixed=fixed,
        features=None if features is None else [str(f) for f in features],
        starts=int(starts),
        wave_speed_cm_s=None if wave_speed_cm_s is None else float(wave_speed_cm_s),
        height_cm=None if height_cm is None else float(height_cm),
        free_hr=bool(free_hr),
        check=bool(check),
        intervals=bool(intervals),
    )
    return json.loads(out)
