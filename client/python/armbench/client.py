"""Client: Simulate, Compare and Control (a law written in Python) on an armbench-server."""
import math
import threading

import grpc
import numpy as np
import yaml
from google.protobuf import json_format

from armbench import files
from armbench.requests import (ArmbenchError, fill_request, load_scenario,  # noqa: F401
                               parse_variants, set_entries)
from armbench.stream_check import IdleWatchdog, StreamCheck, StreamRejected
from armbench.v1 import armbench_pb2 as pb
from armbench.v1 import armbench_pb2_grpc as rpc


def _error(error):
    return ArmbenchError(error.code().name, error.details())


def _summary_only(request):
    """The request's summary_only as its `set` entries leave it (the server applies them: a
    scenario's or an override's `summary_only`)."""
    value = request.summary_only
    for entry in request.set:
        path, _, text = entry.partition("=")
        if path.strip() == "summary_only":
            parsed = yaml.safe_load(text) if text.strip() else False
            value = parsed if isinstance(parsed, bool) else value
    return value


class _CheckedStream:
    """A call's responses, each checked (StreamCheck) before it is yielded, under an idle
    watchdog. A violation or a silence of `idle_timeout` seconds cancels the call and raises
    StreamRejected (its `label` the run concerned); the call's own failure raises its
    grpc.RpcError. Only the time spent waiting for the server counts (not the caller's between
    two reads: a Control law's). `computes_silently`: a Simulate or Compare stream, whose
    watchdog is suspended once a summary-only request's runs compute (after every header the
    server sends nothing until each summary); a Control stream sends an Observation every tick."""

    def __init__(self, call, check, idle_timeout, computes_silently=True):
        self._call = call
        self._check = check
        self._idle_timeout = idle_timeout
        self._computes_silently = computes_silently
        self._watchdog = IdleWatchdog(call.cancel, idle_timeout)

    def __iter__(self):
        return self

    def __next__(self):
        self._watchdog.heard()  # the silence starts now
        try:
            response = next(self._call)
        except StopIteration:
            self._watchdog.stop()
            self._checked("", self._check.end)
            raise
        except grpc.RpcError:
            self._watchdog.stop()
            if self._watchdog.fired:
                rejected = StreamRejected(
                    f"the server sent nothing for {self._idle_timeout:g} s "
                    f"{self._check.position()} (idle_timeout)")
                rejected.label = None
                raise rejected from None
            raise
        kind = response.WhichOneof("kind")
        label = getattr(response, "label", "")
        if kind == "observation":
            self._checked(label, self._check.observation, label)
        elif kind in ("header", "chunk", "summary"):
            self._checked(label, getattr(self._check, kind), label, getattr(response, kind))
        else:
            self._checked(label, self._check.unknown)
        if self._computes_silently and self._check.awaits_only_summaries():
            self._watchdog.suspend()
        return response

    def _checked(self, label, check, *args):
        try:
            check(*args)
        except StreamRejected as rejected:
            self._call.cancel()
            self._watchdog.stop()
            rejected.label = label
            raise

    def cancel(self):
        self._call.cancel()
        self._watchdog.stop()


def _cut_short(error, runs):
    """The ArmbenchError of a call that failed (a grpc.RpcError) or was rejected
    (StreamRejected), after closing each run of `runs` that has no summary with the client's."""
    rejected = isinstance(error, StreamRejected)
    failure = ArmbenchError("DATA_LOSS", str(error)) if rejected else _error(error)
    end = "rejected" if rejected else "cut off"
    for label, run in runs.items():
        if run.header is None:
            continue
        if run.summary is None:
            run._close(end, failure.details)
        elif rejected and error.label == label:
            run.stream, run.stream_error = end, failure.details
    received = {label: run for label, run in runs.items() if run.header is not None}
    failure.runs = received
    failure.run = next(iter(received.values())) if len(runs) == 1 and received else None
    return failure


def _entry_dict(entry):
    """A StoredRunEntry as runs() lists it."""
    return {
        "run_id": entry.run_id,
        "start_time": entry.start_time,
        "end_time": entry.end_time,
        "preset": entry.preset,
        "controller": entry.controller,
        "label": entry.label,
        "reason": pb.EndReason.Name(entry.reason).removeprefix("END_REASON_").lower(),
        "commit": entry.tags.get("commit", entry.provenance.git_commit),
        "git_commit": entry.provenance.git_commit,
        "group": entry.group,
        "tags": dict(entry.tags),
        "metrics": dict(entry.metrics),
        "provenance": json_format.MessageToDict(entry.provenance,
                                                preserving_proto_field_name=True),
    }


class Run:
    """One run as streamed: `signals` maps every signal of the RunHeader (in its order) to a
    numpy array of shape (samples, width), the loop's and those the controller declares (a law
    without a filtered error has no "s"); `units` their units; `metrics` the summary's metrics,
    `metric_info` the server's definition of each (RunHeader.metrics: unit, lower_is_better,
    definition); `scenario` the resolved configuration (a dict in the proto's field names;
    `header.scenario` is the message). A diverged run's end at full rate is `tail`, shaped as
    `signals` (the last RunHeader.divergence_tail_steps physics steps at full rate,
    then the diverging state: `run.tail["zeta"][-1]` is ζ at the divergence); every array in it
    has 0 rows for a run that did not diverge. `stream` says whether the stream delivered the run
    whole ("complete"), or was "cut off" or "rejected" before (see ArmbenchError), and
    `stream_error` why.
    """

    def __init__(self, label=""):
        self.label = label
        self.header = None
        self.summary = None
        self.stream = "complete"
        self.stream_error = ""
        self._columns = {}
        self._tail_columns = {}
        self.signals = {}
        self.tail = {}

    def _add(self, response):
        kind = response.WhichOneof("kind")
        if kind == "header":
            self.header = response.header
            self._columns = {s.name: [] for s in self.header.signals}
            self._tail_columns = {s.name: [] for s in self.header.signals}
        elif kind == "chunk":
            into = (self._tail_columns if response.chunk.divergence_tail else self._columns)
            for column in response.chunk.columns:
                into[column.name].append(np.array(column.values, dtype=np.float64))
        elif kind == "summary":
            self.summary = response.summary
            self._finish()

    def _close(self, end, why):
        """The client's summary of a run whose stream ended before the server's came (as the
        CLI's): cancelled at its last sample, no metrics; `end` "cut off" or "rejected"."""
        t = self._columns.get("t") or []
        samples = sum(len(part) for part in t)
        end_time = float(t[-1][-1]) if samples else 0.0
        self.summary = pb.RunSummary(
            reason=pb.END_REASON_CANCELLED, end_time=end_time, samples=samples,
            tail_samples=sum(len(part) for part in self._tail_columns.get("t") or []),
            detail=f"the stream was {end} ({why}); the samples up to t = {end_time:g} s are "
                   "kept, metrics are not computed")
        self.stream, self.stream_error = end, why
        self._finish()

    def _finish(self):
        for signal in self.header.signals:
            parts = self._columns.get(signal.name) or [np.empty(0)]
            self.signals[signal.name] = np.concatenate(parts).reshape(-1, signal.width)
            parts = self._tail_columns.get(signal.name) or [np.empty(0)]
            self.tail[signal.name] = np.concatenate(parts).reshape(-1, signal.width)
        self._columns = {}
        self._tail_columns = {}

    @property
    def run_id(self):
        return self.header.run_id

    @property
    def dof(self):
        return self.header.dof

    @property
    def scenario(self):
        return json_format.MessageToDict(self.header.scenario, preserving_proto_field_name=True)

    @property
    def units(self):
        """Signal name → unit for this plant ("rad", "N·m"; "" when dimensionless)."""
        return {s.name: s.unit for s in self.header.signals}

    @property
    def metrics(self):
        return dict(self.summary.metrics)

    @property
    def metric_info(self):
        """Metric name → its MetricInfo (unit, lower_is_better, definition) from the header."""
        return {m.name: m for m in self.header.metrics}

    @property
    def reason(self):
        """"completed", "diverged" or "cancelled"."""
        return pb.EndReason.Name(self.summary.reason).removeprefix("END_REASON_").lower()

    def __getitem__(self, signal):
        return self.signals[signal]

    def save(self, path):
        """Writes the run to `path`: .npz (numpy), .mat (MATLAB, scipy) or .h5 (HDF5, h5py),
        by its suffix; armbench.load(path) reads it back (armbench/files.py)."""
        files.save(self, path)

    def columns(self):
        """The column names of the CLI's trajectory.csv for this run, in order: scalar signals
        by name, per-joint ones by name and 1-based joint index (q1, q2, …)."""
        names = []
        for s in self.header.signals:
            per_joint = s.shape == pb.SIGNAL_SHAPE_PER_JOINT or (
                s.shape == pb.SIGNAL_SHAPE_UNSPECIFIED and s.width != 1)
            names += [f"{s.name}{j}" for j in range(1, s.width + 1)] if per_joint else [s.name]
        return names

    def to_dataframe(self, tail=False):
        """The samples (`tail`: the divergence tail) as a pandas DataFrame with the columns of
        trajectory.csv (columns()). Needs pandas (Debian: python3-pandas)."""
        try:
            import pandas
        except ImportError:
            raise ImportError("to_dataframe needs pandas (Debian: python3-pandas); run.signals "
                              "holds the same as numpy arrays") from None
        arrays = self.tail if tail else self.signals
        values = np.hstack([arrays[s.name] for s in self.header.signals])
        return pandas.DataFrame(values, columns=self.columns())

    def __repr__(self):
        samples = len(self.signals["t"]) if "t" in self.signals else 0
        return (f"Run({self.label or self.run_id!r}, {self.reason}, {samples} samples, "
                f"{len(self.metrics)} metrics)")


def _vector(values):
    return np.fromiter(values, np.float64, len(values))  # a third of np.array()'s time


class Observation:
    """What the law sees at one control tick: `tick` (0-based), t [s] and numpy vectors (dim m)
    q [rad], dq [rad/s], q_ref [rad], dq_ref [rad/s], ddq_ref [rad/s²]; `e = q - q_ref`,
    `de = dq - dq_ref`; `dt` the physics step and `control_period` the time to the next tick
    [s] (the law's own integration step h), both from the run's resolved options. The vectors
    are made on first use (the lockstep loop's main cost in Python)."""

    __slots__ = ("tick", "t", "dt", "control_period", "_message", "_q", "_dq", "_q_ref",
                 "_dq_ref", "_ddq_ref")

    def __init__(self, message, dt=0.0, control_period=0.0):
        self.tick = message.tick
        self.t = message.t
        self.dt = dt
        self.control_period = control_period
        self._message = message
        self._q = self._dq = self._q_ref = self._dq_ref = self._ddq_ref = None

    @property
    def q(self):
        if self._q is None:
            self._q = _vector(self._message.q)
        return self._q

    @property
    def dq(self):
        if self._dq is None:
            self._dq = _vector(self._message.dq)
        return self._dq

    @property
    def q_ref(self):
        if self._q_ref is None:
            self._q_ref = _vector(self._message.q_ref)
        return self._q_ref

    @property
    def dq_ref(self):
        if self._dq_ref is None:
            self._dq_ref = _vector(self._message.dq_ref)
        return self._dq_ref

    @property
    def ddq_ref(self):
        if self._ddq_ref is None:
            self._ddq_ref = _vector(self._message.ddq_ref)
        return self._ddq_ref

    @property
    def e(self):
        return self.q - self.q_ref

    @property
    def de(self):
        return self.dq - self.dq_ref


class State:
    """A signal a Python law declares (run_controller's `states`), recorded, streamed and
    summarised like a built-in law's: `per_joint` (m values) or one; `adaptive` (a state the law
    integrates: metrics max_NAME and final_NAME) or derived; `unit` as powers of the plant's
    position unit (rad), input unit (N·m) and the second, e.g. (0, 0, -1) for 1/s; `doc` one
    line."""

    def __init__(self, name, per_joint=False, adaptive=False, unit=(0, 0, 0), doc=""):
        self.name, self.per_joint, self.adaptive, self.unit, self.doc = (
            name, per_joint, adaptive, tuple(unit), doc)

    def _message(self):
        position, input_, time = self.unit
        return pb.ControlState(name=self.name, per_joint=self.per_joint, adaptive=self.adaptive,
                               position_power=position, input_power=input_, time_power=time,
                               doc=self.doc)


class Hold:
    """What a run_controller law returns to answer several control ticks at once (the batched
    lockstep): `answer` (u, or (u, states) for a law that declares states) applies to this tick
    and to the next `ticks` ones, which the server runs without sending their observations. The
    samples are those of a law that returned the same answer at each of those ticks (one that
    holds its output, e.g. a law slower than the control period); only the round trips go."""

    __slots__ = ("answer", "ticks")

    def __init__(self, answer, ticks):
        if not (isinstance(ticks, int) and 0 <= ticks < 2**32):
            raise ValueError(f"Hold.ticks: must be an int in [0, 2**32), got {ticks!r}")
        self.answer, self.ticks = answer, ticks


def _state_packer(declared, m):
    """A function of a law's returned states (a dict by name or a sequence in declaration
    order, each a number or, per joint, m numbers) to the flat list ControlAction.states; a
    ValueError names what does not fit. Made once per run: it runs at every tick."""
    names = [d.name for d in declared]
    widths = [m if d.per_joint else 1 for d in declared]

    def mismatch(values):
        if isinstance(values, dict):
            unknown = sorted(set(values) - set(names))
            if unknown:
                return (f"states: {', '.join(unknown)} not declared (declared: "
                        f"{', '.join(names)})")
            missing = [n for n in names if n not in values]
            return f"states: no value for {', '.join(missing)}"
        return f"states: {len(names)} declared, {len(values)} returned"

    def pack(values):
        if len(values) != len(names):
            raise ValueError(mismatch(values))
        if isinstance(values, dict):
            try:
                values = [values[n] for n in names]
            except KeyError:
                raise ValueError(mismatch(values)) from None
        flat = []
        for name, width, value in zip(names, widths, values):
            if width == 1 and isinstance(value, (float, int)):
                flat.append(value)  # the common scalar, without numpy's round trip
                continue
            value = np.asarray(value, dtype=np.float64).ravel()
            if value.size != width:
                raise ValueError(f"states: {name} must have {width} value(s), got {value.size}")
            flat += value.tolist()
        return flat

    return pack


def channel_credentials(tls_ca=None, tls_cert=None, tls_key=None):
    """TLS credentials for a channel, as the CLI's --tls-ca/--tls-cert/--tls-key: the server is
    verified against the CA in the PEM file `tls_ca` (None: the system's roots); `tls_cert` and
    `tls_key` (PEM files, both or neither) are this client's certificate for a server that
    requires one (--tls-client-ca). A file that cannot be read raises OSError."""
    if (tls_cert is None) != (tls_key is None):
        raise ValueError("a client certificate needs both tls_cert and tls_key")

    def read(path):
        with open(path, "rb") as f:
            return f.read()

    return grpc.ssl_channel_credentials(
        root_certificates=read(tls_ca) if tls_ca else None,
        private_key=read(tls_key) if tls_key else None,
        certificate_chain=read(tls_cert) if tls_cert else None)


class Client:
    """A connection to armbench-server at `target` ("127.0.0.1:50051"): plaintext, or TLS when
    any of `tls_ca`, `tls_cert`, `tls_key` is given (see channel_credentials). Every stream is
    checked (armbench.stream_check) and given up when it sends nothing for `idle_timeout`
    seconds (ArmbenchError DATA_LOSS)."""

    def __init__(self, target="127.0.0.1:50051", tls_ca=None, tls_cert=None, tls_key=None,
                 idle_timeout=60.0):
        if not (isinstance(idle_timeout, (int, float)) and math.isfinite(idle_timeout)
                and idle_timeout > 0):
            raise ValueError(f"idle_timeout: must be a number > 0 [s], got {idle_timeout!r}")
        self.target = target
        # How long a run's stream may send nothing before the call is given up [s]; a
        # summary-only run is silent while it computes and not bounded by it.
        self.idle_timeout = idle_timeout
        # Lockstep calls gain nothing from transparent retries, which buffer every message.
        options = [("grpc.enable_retries", 0)]
        if tls_ca is None and tls_cert is None and tls_key is None:
            self._channel = grpc.insecure_channel(target, options=options)
        else:
            self._channel = grpc.secure_channel(
                target, channel_credentials(tls_ca, tls_cert, tls_key), options=options)
        self._stub = rpc.ArmBenchStub(self._channel)

    def close(self):
        self._channel.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # Catalogues.

    def presets(self):
        """{name: description} of the server's presets."""
        try:
            response = self._stub.ListPresets(pb.ListPresetsRequest())
        except grpc.RpcError as error:
            raise _error(error) from None
        return {p.name: p.description for p in response.presets}

    def controllers(self, preset=""):
        """{name: description} of the server's controllers."""
        try:
            response = self._stub.ListControllers(pb.ListControllersRequest(preset=preset))
        except grpc.RpcError as error:
            raise _error(error) from None
        return {c.name: c.description for c in response.controllers}

    def models(self):
        """{name: ModelInfo} of the server's bundled arms (scene.arm.model): dof, joints with
        their limits, description with the source of the parameters, and the URDF text."""
        try:
            response = self._stub.ListModels(pb.ListModelsRequest())
        except grpc.RpcError as error:
            raise _error(error) from None
        return {m.name: m for m in response.models}

    # Runs. Every request is: the scenario (a dict or a YAML file's path, as the CLI's
    # --scenario), then `preset`, then `controller`, then `overrides` ({PATH: value} or
    # ["PATH=VALUE", …], as the CLI's --set), applied by the server in that order.

    def simulate(self, preset=None, overrides=None, scenario=None, controller=None,
                 summary_only=False, tags=None):
        """Runs one simulation; returns a Run. `tags` ({"branch": "main"}) are kept with the
        run by a server with a results store (runs() filters on them)."""
        request = pb.SimulateRequest(summary_only=summary_only)
        fill_request(request, scenario, preset, controller)
        request.context.tags.update(tags or {})
        request.set.extend(set_entries(overrides))
        run = Run(controller or "")
        stream = _CheckedStream(self._stub.Simulate(request),
                                StreamCheck([""], _summary_only(request)), self.idle_timeout)
        try:
            for response in stream:
                run._add(response)
        except (grpc.RpcError, StreamRejected) as error:
            raise _cut_short(error, {"": run}) from None
        return run

    def compare(self, controllers, preset=None, overrides=None, scenario=None,
                summary_only=False, tags=None):
        """Runs one scenario under several controllers concurrently; returns {label: Run} in
        the order given. Each entry is the CLI's `--controllers` entry: NAME, or a variant
        NAME:PARAM=VALUE[:…] ("proposed:k=50", labelled by itself; the same entry twice gets
        "#2"). `controller.NAME.FIELD` overrides reach every run of NAME; `tags` as for
        simulate."""
        request = pb.CompareRequest(summary_only=summary_only)
        request.context.tags.update(tags or {})
        tree = load_scenario(scenario) if isinstance(scenario, str) else dict(scenario or {})
        per_controller = tree.pop("controller", None) or {}
        fill_request(request, tree, preset)
        entries = []
        variants = parse_variants(controllers)
        for label, controller in variants:
            request.runs.add(label=label, controller=controller)
        # The scenario's per-controller overrides ({controller: {proposed: {k: 50}}}).
        for name, params in per_controller.items():
            entries += set_entries({f"controller.{name}": params or {}})
        request.set.extend(entries + set_entries(overrides))
        runs = {label: Run(label) for label, _ in variants}
        stream = _CheckedStream(self._stub.Compare(request),
                                StreamCheck(runs, _summary_only(request)), self.idle_timeout)
        try:
            for response in stream:
                runs[response.label]._add(response)
        except (grpc.RpcError, StreamRejected) as error:
            raise _cut_short(error, runs) from None
        return runs

    # The results store (a server started with --store): every run it ended.

    def runs(self, preset=None, controller=None, label=None, tags=None, commit=None, since=None,
             until=None, group=None, limit=100):
        """The stored runs that match every filter given, newest first, at most `limit`: a list
        of dicts {run_id, start_time, end_time, preset, controller, label, reason, commit,
        git_commit, group, tags, metrics, provenance}. `since`/`until`: UTC ISO 8601 times;
        `commit`: the runs' commit tag or armbench's git commit. runs_frame() gives the same
        as a pandas DataFrame."""
        if not (isinstance(limit, int) and limit >= 1):
            raise ValueError(f"limit: must be an integer >= 1, got {limit!r}")
        request = pb.ListRunsRequest(filter=pb.RunFilter(
            preset=preset or "", controller=controller or "", label=label or "",
            tags=dict(tags or {}), commit=commit or "", since=since or "", until=until or "",
            group=group or ""))
        entries = []
        while len(entries) < limit:
            request.page_size = min(1000, limit - len(entries))
            try:
                page = self._stub.ListRuns(request)
            except grpc.RpcError as error:
                raise _error(error) from None
            entries += page.runs
            if not page.next_page_token:
                break
            request.page_token = page.next_page_token
        return [_entry_dict(e) for e in entries]

    def runs_frame(self, **filters):
        """runs(**filters) as a pandas DataFrame: a row per run, a column per entry field and
        one per metric (NaN where a run lacks it). Needs pandas (Debian: python3-pandas)."""
        try:
            import pandas
        except ImportError:
            raise ImportError("runs_frame needs pandas (Debian: python3-pandas); runs() gives "
                              "the same as a list") from None
        rows = []
        for entry in self.runs(**filters):
            row = {k: v for k, v in entry.items() if k not in ("metrics", "provenance", "tags")}
            row.update(entry["metrics"])
            rows.append(row)
        return pandas.DataFrame(rows)

    def run(self, run_id):
        """The stored run `run_id` as a Run (as simulate returns it: header, signals when the
        server stored the samples, summary), with `entry` its stored entry (tags, provenance)."""
        try:
            stored = self._stub.GetRun(pb.GetRunRequest(run_id=run_id))
        except grpc.RpcError as error:
            raise _error(error) from None
        run = Run(stored.entry.label)
        run._add(pb.SimulateResponse(header=stored.header))
        for chunk in stored.chunks:
            run._add(pb.SimulateResponse(chunk=chunk))
        run._add(pb.SimulateResponse(summary=stored.summary))
        run.entry = stored.entry
        return run

    def run_controller(self, fn, preset=None, overrides=None, scenario=None, label="python",
                       tick_timeout=None, summary_only=False, states=()):
        """Runs one simulation whose controller is `fn`: at every control tick the server sends
        an Observation and applies u = fn(obs) (m finite values, held until the next tick).
        Plant, faults, reference, metrics and recording are the server's, so the Run compares
        with a built-in law's. A law that declares `states` ([State("zeta", adaptive=True)])
        returns `(u, values)`, values a dict by name or a sequence in their order, each its value
        at obs.t; they are recorded as the run's signals like a built-in law's (and an adaptive
        one's max_/final_ metrics computed). A law that holds its output returns
        `Hold(answer, ticks)` to answer the next `ticks` ticks too, without their round trips
        (the same samples as answering each of them with that answer). An exception in `fn`
        cancels the run and is raised here."""
        declared = list(states)
        start = pb.ControlStart(label=label, summary_only=summary_only,
                                states=[d._message() for d in declared])
        if tick_timeout is not None:
            start.tick_timeout = tick_timeout
        fill_request(start, scenario, preset)
        start.set.extend(set_entries(overrides))
        run = Run(label)
        failure = []
        ready, done = threading.Event(), threading.Event()
        reading = threading.Lock()  # held while the loop reads a response
        shared = {"stop": False}

        # The request iterator runs the lockstep loop itself: it reads the next response and
        # answers an observation by yielding u, so the law runs on gRPC's sending thread with
        # no hand-off of its own.
        action = pb.ControlRequest(action=pb.ControlAction())
        answer = action.action.u
        answer_states = action.action.states
        periods = []  # (dt, control period) once the header came

        def requests():
            pack_states = None  # made once the header gave the dof
            yield pb.ControlRequest(start=start)
            ready.wait()
            try:
                while True:
                    with reading:
                        if shared["stop"]:
                            return
                        response = next(shared["call"], None)
                        if response is None:
                            return
                        if response.WhichOneof("kind") != "observation":
                            run._add(response)
                            if run.header is not None and not periods:
                                options = run.header.scenario.options
                                periods.extend([options.dt, options.control_period or
                                                options.dt])
                            continue
                        u = fn(Observation(response.observation, *periods))
                    hold = 0
                    if isinstance(u, Hold):
                        u, hold = u.answer, u.ticks
                    if declared:
                        if not (isinstance(u, tuple) and len(u) == 2):
                            raise ValueError("a law that declares states returns (u, states), "
                                             f"got {type(u).__name__}")
                        u, values = u
                        if pack_states is None:
                            pack_states = _state_packer(declared, run.header.dof)
                        answer_states[:] = pack_states(values)
                    # One message reused: gRPC serializes it before pulling the next one.
                    answer[:] = np.asarray(u, dtype=np.float64).ravel().tolist()
                    action.action.tick = response.observation.tick  # the tick it answers
                    action.action.hold_ticks = hold
                    yield action
            except grpc.RpcError:
                pass  # reported by the call itself
            except BaseException as exc:  # noqa: BLE001 — re-raised on the caller's thread
                failure.append(exc)
                shared["call"].cancel()
            finally:
                done.set()

        call = self._stub.Control(requests())
        # The loop reads the call through the stream's checks: a violation raised there ends it.
        shared["call"] = _CheckedStream(call, StreamCheck([""], _summary_only(start)),
                                        self.idle_timeout, computes_silently=False)
        ready.set()
        # Waiting on the call itself would wake this thread at every message (the call's
        # condition is notified per event): wait for the loop's end instead. A call that ends
        # while the loop waits to send is no longer pulled from: read what it left here.
        while not done.wait(0.1):
            if call.done():
                with reading:
                    shared["stop"] = True
                    try:
                        for response in shared["call"]:
                            if response.WhichOneof("kind") != "observation":
                                run._add(response)
                    except grpc.RpcError:
                        pass
                    except StreamRejected as exc:
                        failure.append(exc)
                break
        code = call.code()
        if failure and isinstance(failure[0], StreamRejected):
            raise _cut_short(failure[0], {"": run})
        if failure:
            raise failure[0]
        if code != grpc.StatusCode.OK:
            # What was streamed, with the summary saying why when the server sent it.
            raise _cut_short(call, {"": run})
        return run
