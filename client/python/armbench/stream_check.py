"""What the Python client trusts of a run stream (Simulate, Compare, Control): only what it has
checked. The same rules, bounds and messages as the CLI's client/stream_check.h, whose
comment states the stream's contract; a violation raises StreamRejected ("the server sent …").

    check = StreamCheck(["pd", "proposed"], summary_only=False)
    check.header("pd", response.header)   # raises StreamRejected
"""
import math
import re
import threading
import time

from armbench.v1 import armbench_pb2 as pb

# The client's bounds on a run's header (client/stream_check.h has the same).
MAX_DOF = 1024
MAX_SIGNALS = 256
MAX_METRICS = 1024
MAX_NAME_BYTES = 64  # signal and metric names, units

_SAFE_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
_REASONS = {pb.END_REASON_COMPLETED, pb.END_REASON_DIVERGED, pb.END_REASON_CANCELLED}


class StreamRejected(Exception):
    """The server broke the stream's contract: `str()` is "the server sent …"."""


def is_safe_name(name):
    """A letter or '_', then letters, digits and '_', at most MAX_NAME_BYTES: a CSV header, a
    plot or a JSON key may carry it as it is (nothing a spreadsheet reads as a formula)."""
    return 0 < len(name) <= MAX_NAME_BYTES and _SAFE_NAME.match(name) is not None


def _shown(text):
    """A string the server sent, printable in a message (as the CLI's: C-escaped, 64 chars)."""
    escaped = "".join(_escape(c) for c in text[:64].encode("utf-8", "surrogateescape"))
    return f'"{escaped}{"..." if len(text) > 64 else ""}"'


def _escape(byte):
    special = {0x0A: "\\n", 0x0D: "\\r", 0x09: "\\t", 0x22: '\\"', 0x27: "\\'", 0x5C: "\\\\"}
    if byte in special:
        return special[byte]
    return chr(byte) if 0x20 <= byte < 0x7F else f"\\x{byte:02x}"


def _of(label):
    return " of the run" if label == "" else f" of run '{label}'"


def _safe_unit(unit):
    return len(unit.encode("utf-8")) <= MAX_NAME_BYTES and not any(
        ord(c) < 0x20 or ord(c) == 0x7F for c in unit)


def _sent(what):
    return StreamRejected(f"the server sent {what}")


def _number(value):
    """A double as the CLI prints it (absl::StrCat: %g, six digits)."""
    return f"{value:g}"


class _Run:
    def __init__(self):
        self.has_header = self.has_summary = self.in_tail = False
        self.names, self.widths = [], []
        self.expected = self.chunk_samples = self.tail_limit = 0
        self.samples = self.tail = 0


class StreamCheck:
    """The checks of one stream, message by message; each raises StreamRejected naming the run
    (Compare) and what was wrong. `labels`: the runs asked for (Simulate, Control: [""])."""

    def __init__(self, labels, summary_only):
        self._labels = list(labels)
        self._summary_only = summary_only
        self._runs = {label: _Run() for label in self._labels}
        self._headers = 0
        self._last = ("nothing", "")

    def _find(self, label, what):
        run = self._runs.get(label)
        if run is None:
            raise _sent(f"{what} of run {_shown(label)}, which was not asked for (runs: "
                        f"{', '.join(self._labels)})")
        return run

    def header(self, label, h):
        run = self._find(label, "a header")
        of = _of(label)
        if run.has_header:
            raise _sent(f"a second header{of}")
        _check_header(of, h)
        run.has_header = True
        run.names = [s.name for s in h.signals]
        run.widths = [s.width for s in h.signals]
        run.expected = h.expected_samples
        run.chunk_samples = h.chunk_samples
        run.tail_limit = min(h.divergence_tail_steps, h.total_steps) + 1
        self._headers += 1
        self._last = ("header", label)

    def chunk(self, label, c):
        run = self._find(label, "a chunk")
        of = _of(label)
        if not run.has_header:
            raise _sent(f"a chunk{of} before its header")
        if run.has_summary:
            raise _sent(f"a chunk{of} after its summary")
        if self._summary_only:
            raise _sent(f"a chunk{of}, which asked for no samples (summary_only)")
        tail = c.divergence_tail
        what = ("a divergence-tail chunk" if tail else "a chunk") + of
        if not tail and run.in_tail:
            raise _sent(f"{what} after its divergence tail")
        n = c.sample_count
        if n < 1 or n > run.chunk_samples:
            raise _sent(f"{what} with {n} samples (must be in [1, {run.chunk_samples}], the "
                        "header's chunk_samples)")
        following = run.tail if tail else run.samples
        if c.first_sample != following:
            raise _sent(f"{what} starting at {'tail sample ' if tail else 'sample '}"
                        f"{c.first_sample}, not at {following} (samples must be contiguous)")
        if not tail and following + n > run.expected:
            raise _sent(f"{what} with samples {following}..{following + n - 1}, past the "
                        f"header's {run.expected} expected samples")
        if tail and following + n > run.tail_limit:
            raise _sent(f"{what} with tail samples {following}..{following + n - 1}, past the "
                        f"header's divergence tail of {run.tail_limit} samples")
        if len(c.columns) != len(run.names):
            raise _sent(f"{what} with {len(c.columns)} columns, not the header's "
                        f"{len(run.names)} signals")
        for i, column in enumerate(c.columns):
            if column.name != run.names[i]:
                raise _sent(f"{what} whose column {i + 1} is {_shown(column.name)}, not the "
                            f"header's '{run.names[i]}'")
            if len(column.values) != n * run.widths[i]:
                raise _sent(f"{what} whose column '{run.names[i]}' has {len(column.values)} "
                            f"values, not {n} samples × width {run.widths[i]}")
        if tail:
            run.tail += n
        else:
            run.samples += n
        run.in_tail = run.in_tail or tail
        self._last = ("chunk", label)

    def summary(self, label, s):
        run = self._find(label, "a summary")
        of = _of(label)
        if not run.has_header:
            raise _sent(f"a summary{of} before its header")
        if run.has_summary:
            raise _sent(f"a second summary{of}")
        self._check_summary(of, run, s)
        run.has_summary = True
        self._last = ("summary", label)

    def _check_summary(self, of, run, s):
        summary = f"a summary{of}"
        if s.reason not in _REASONS:
            raise _sent(f"{summary} with end reason {s.reason} (not one of completed, diverged, "
                        "cancelled)")
        if self._summary_only:
            if s.samples < 0 or s.samples > run.expected:
                raise _sent(f"{summary} counting {s.samples} samples (the header expects "
                            f"{run.expected})")
            if s.tail_samples != 0:
                raise _sent(f"{summary} counting {s.tail_samples} divergence-tail samples of a "
                            "summary-only run")
        else:
            if s.samples != run.samples:
                raise _sent(f"{summary} counting {s.samples} samples after {run.samples} arrived")
            if s.tail_samples != run.tail:
                raise _sent(f"{summary} counting {s.tail_samples} divergence-tail samples after "
                            f"{run.tail} arrived")
        if s.reason == pb.END_REASON_COMPLETED and s.samples != run.expected:
            raise _sent(f"{summary} saying completed after {s.samples} of the header's "
                        f"{run.expected} expected samples")

        def finite(what, value):
            if not math.isfinite(value):
                raise _sent(f"{summary} whose {what} is {_number(value)} (must be finite)")

        finite("end_time", s.end_time)
        finite("wall_time_s", s.wall_time_s)
        if s.HasField("fault_time"):
            finite("fault_time", s.fault_time)
        if len(s.metrics) + len(s.undefined_metrics) > MAX_METRICS:
            raise _sent(f"{summary} with {len(s.metrics) + len(s.undefined_metrics)} metrics (at "
                        f"most {MAX_METRICS})")

        def name(text):
            if not is_safe_name(text):
                raise _sent(f"{summary} naming a metric {_shown(text)} (a name must be a letter "
                            "or '_', then letters, digits or '_', at most "
                            f"{MAX_NAME_BYTES} characters)")

        for metric in sorted(s.metrics):
            name(metric)
            finite(f"metric '{metric}'", s.metrics[metric])
        for metric in s.undefined_metrics:
            name(metric)

    def observation(self, label=""):
        """A Control stream's Observation: only between the run's header and its summary."""
        run = self._find(label, "an observation")
        if not run.has_header:
            raise _sent(f"an observation{_of(label)} before its header")
        if run.has_summary:
            raise _sent(f"an observation{_of(label)} after its summary")

    def unknown(self):
        raise _sent("a message that is no header, chunk or summary")

    def end(self):
        """At the stream's end (the call ended OK): every run sent its header and summary."""
        for label in self._labels:
            run = self._runs[label]
            if not run.has_header:
                raise _sent(f"no header{_of(label)} before it ended the stream")
            if not run.has_summary:
                raise _sent(f"no summary{_of(label)} before it ended the stream (after "
                            f"{run.samples} of {run.expected} samples)")

    def awaits_only_summaries(self):
        """True once a summary-only stream has sent every header: the runs compute silently."""
        return self._summary_only and self._headers == len(self._labels)

    def position(self):
        """Where the stream stands, for a message about its silence (as the CLI's)."""
        kind, label = self._last
        of = _of(label)
        if kind == "nothing":
            return "before any header"
        if kind == "header":
            return f"after the header{of}"
        if kind == "summary":
            return f"after the summary{of}"
        run = self._runs[label]
        return (f"after tail sample {run.tail - 1}{of}" if run.in_tail
                else f"after sample {run.samples - 1}{of}")


def _check_header(of, h):
    header = f"a header{of}"
    dof = h.dof
    if not 1 <= dof <= MAX_DOF:
        raise _sent(f"{header} with dof {dof} (must be in [1, {MAX_DOF}])")
    if not 1 <= len(h.signals) <= MAX_SIGNALS:
        raise _sent(f"{header} with {len(h.signals)} signals (must be in [1, {MAX_SIGNALS}])")

    def bad_name(what, text):
        return _sent(f"{header} naming a {what} {_shown(text)} (a name must be a letter or '_', "
                     f"then letters, digits or '_', at most {MAX_NAME_BYTES} characters)")

    seen = set()
    for s in h.signals:
        if not is_safe_name(s.name):
            raise bad_name("signal", s.name)
        if s.name in seen:
            raise _sent(f"{header} naming signal '{s.name}' twice")
        seen.add(s.name)
        signal = f"{header} whose signal '{s.name}'"
        if s.shape == pb.SIGNAL_SHAPE_SCALAR and s.width != 1:
            raise _sent(f"{signal} has width {s.width} (a scalar's is 1)")
        if s.shape == pb.SIGNAL_SHAPE_PER_JOINT and s.width != dof:
            raise _sent(f"{signal} has width {s.width} (a per-joint signal's is the dof, {dof})")
        if s.shape not in (pb.SIGNAL_SHAPE_SCALAR, pb.SIGNAL_SHAPE_PER_JOINT):
            raise _sent(f"{signal} has shape {s.shape} (scalar or per joint)")
        if not _safe_unit(s.unit):
            raise _sent(f"{signal} has unit {_shown(s.unit)} (control characters or over "
                        f"{MAX_NAME_BYTES} bytes)")
    if len(h.metrics) > MAX_METRICS:
        raise _sent(f"{header} with {len(h.metrics)} metrics (at most {MAX_METRICS})")
    seen = set()
    for m in h.metrics:
        if not is_safe_name(m.name):
            raise bad_name("metric", m.name)
        if m.name in seen:
            raise _sent(f"{header} naming metric '{m.name}' twice")
        seen.add(m.name)
        if not _safe_unit(m.unit):
            raise _sent(f"{header} whose metric '{m.name}' has unit {_shown(m.unit)} (control "
                        f"characters or over {MAX_NAME_BYTES} bytes)")
    if h.total_steps < 0 or h.expected_samples < 0 or h.expected_samples > h.total_steps:
        raise _sent(f"{header} with expected_samples {h.expected_samples} and total_steps "
                    f"{h.total_steps} (0 <= expected_samples <= total_steps: a sample is a step)")
    if h.chunk_samples < 1:
        raise _sent(f"{header} with chunk_samples {h.chunk_samples} (must be >= 1)")
    if h.divergence_tail_steps < 0:
        raise _sent(f"{header} with divergence_tail_steps {h.divergence_tail_steps} (must be "
                    ">= 0)")


def sweep_result(response, answered):
    """A Sweep's result checked as the CLI's study checks it (client/study_runner.cc): its header
    and summary as a summary-only run stream's, and that it answers a run the call asked for, once.
    `answered`: {(point, variant): bool} of the call's runs, updated. Returns False for a cancelled
    run (not a result: its run is asked again), True for a result."""
    if response.summary.reason == pb.END_REASON_CANCELLED:
        return False
    of = f" of point {response.point} ({_shown(response.variant)})"
    key = (response.point, response.variant)
    if key not in answered:
        raise _sent(f"a result{of}, which the call did not ask for")
    if answered[key]:
        raise _sent(f"a second result{of}")
    check = StreamCheck([""], summary_only=True)
    _check_header(of, response.header)
    run = _Run()
    run.expected = response.header.expected_samples
    check._check_summary(of, run, response.summary)
    answered[key] = True
    return True


class IdleWatchdog:
    """Cancels a call (`cancel()`) when it has sent nothing for `timeout` seconds: a server that
    sends a header and then nothing must not hold the client forever. heard() after every
    message; suspend() from where silence is expected (a summary-only run computing); stop() at
    the end. The watching thread wakes at each deadline only (no poll)."""

    def __init__(self, cancel, timeout):
        self._cancel = cancel
        self._timeout = timeout
        self._deadline = time.monotonic() + timeout
        self._wake = threading.Condition()
        self._suspended = self._stopped = False
        self.fired = False
        self._thread = threading.Thread(target=self._watch, daemon=True)
        self._thread.start()

    def heard(self):
        # No notify: the watcher wakes at the old deadline and waits on to the new one.
        self._deadline = time.monotonic() + self._timeout

    def suspend(self):
        with self._wake:
            self._suspended = True
            self._wake.notify_all()

    def stop(self):
        with self._wake:
            self._stopped = True
            self._wake.notify_all()
        self._thread.join()

    def _watch(self):
        with self._wake:
            while not self._stopped:
                if self._suspended:
                    self._wake.wait()
                    continue
                left = self._deadline - time.monotonic()
                if left <= 0:
                    self.fired = True
                    break
                self._wake.wait(left)
        if self.fired:
            self._cancel()  # outside the lock
