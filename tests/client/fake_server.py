"""A fake armbench.v1.ArmBench on a loopback port that plays one hostile server per call, for the
tests of both clients: the CLI (tests/client/hostile_server_test.py runs the `armbench` binary
against it) and the Python module meet the same bytes.

The preset of a Simulate, Compare or Control request names the behaviour (BEHAVIOURS below; a
Sweep's first run's, SWEEP_BEHAVIOURS), so neither client needs a hook:
`armbench run --preset endless`, `client.simulate(preset="endless")`.
Every call is recorded (FakeServer.calls): what it sent and whether the client cancelled it, with
an Event set when the call is over, so a test can wait for the fake's side of a call instead of
sleeping. A behaviour that would stream forever or wait forever gives up after a cap (CAP_CHUNKS,
CAP_WAIT_S) and records that it did: the test then fails instead of hanging."""
import threading
from concurrent import futures

import grpc

from armbench.v1 import armbench_pb2 as pb
from armbench.v1 import armbench_pb2_grpc as rpc

# The run every behaviour starts from: 2 joints, 500 samples in chunks of 100 (dt 1 ms, 0.5 s).
DOF = 2
EXPECTED = 500
CHUNK = 100
# What an endless or silent behaviour gives up at, so that a client that never stops fails the
# test (the fake's record says so) instead of hanging it.
CAP_CHUNKS = 20_000
CAP_WAIT_S = 60.0
# How long the summary-only run computes silently (summary_only_slow).
SLOW_SUMMARY_S = 6.0


def header(**overrides):
    """A well-formed RunHeader of the fake's run; `overrides` replace its fields."""
    h = pb.RunHeader(run_id="fake-1", server_version="fake armbench", dof=DOF,
                     total_steps=EXPECTED, expected_samples=EXPECTED, chunk_samples=CHUNK,
                     divergence_tail_steps=10)
    h.scenario.preset = "fake"
    h.scenario.controller.pd.SetInParent()
    h.scenario.options.dt = 0.001
    h.scenario.options.duration = EXPECTED * 0.001
    h.scenario.options.decimation = 1
    h.scenario.options.chunk_samples = CHUNK
    scalar, per_joint = pb.SIGNAL_SHAPE_SCALAR, pb.SIGNAL_SHAPE_PER_JOINT
    for name, shape, unit in (("t", scalar, "s"), ("q", per_joint, "rad"),
                              ("u", per_joint, "N·m")):
        h.signals.add(name=name, width=1 if shape == scalar else DOF, unit=unit, shape=shape,
                      source=pb.SIGNAL_SOURCE_LOOP)
    h.metrics.add(name="rms_e", unit="rad", lower_is_better=True, definition="RMS of ‖e‖")
    for field, value in overrides.items():
        if field == "signals":
            del h.signals[:]
            h.signals.extend(value)
        else:
            setattr(h, field, value)
    return h


def chunk(first, count=CHUNK, signals=None):
    """Samples first..first+count-1 of the fake's run: t = k·1 ms, q = (k, k), u = (0.5, 0.5)."""
    c = pb.SampleChunk(first_sample=first, sample_count=count)
    for s in signals or header().signals:
        values = []
        for k in range(first, first + count):
            if s.name == "t":
                values.append(k * 0.001)
            else:
                values.extend([float(k) if s.name == "q" else 0.5] * s.width)
        c.columns.add(name=s.name, values=values)
    return c


def summary(samples=EXPECTED, reason=pb.END_REASON_COMPLETED, detail=""):
    s = pb.RunSummary(reason=reason, detail=detail, end_time=samples * 0.001, steps=samples,
                      samples=samples, wall_time_s=0.01)
    if reason == pb.END_REASON_COMPLETED:
        s.metrics["rms_e"] = 0.25
    return s


def samples(count):
    """The chunks of the first `count` samples."""
    return [("chunk", chunk(first, min(CHUNK, count - first))) for first in range(0, count, CHUNK)]


# A behaviour: the messages of one run, in order, as (kind, message) events; kind "abort" ends
# the call with (code, details), "endless" streams chunks until the client stops reading,
# "silence" sends nothing more until the client gives up, "pause" sends nothing for that many
# seconds (unless the client gives up first), "label" tags the messages that follow with another
# label (Compare).
BEHAVIOURS = {
    # A well-formed run: the clients' baseline.
    "good": lambda: [("header", header()), *samples(EXPECTED), ("summary", summary())],
    # A broken stream: samples past the header's 500, forever.
    "endless": lambda: [("header", header()), *samples(EXPECTED), ("endless", None)],
    # A broken stream: a header, then nothing (the client's idle timeout must end the call).
    "silent": lambda: [("header", header()), ("silence", None)],
    # A broken stream: a signal of width 2^31 - 1.
    "wide": lambda: [("header", header(signals=[
        pb.SignalInfo(name="t", width=1, shape=pb.SIGNAL_SHAPE_SCALAR),
        pb.SignalInfo(name="q", width=2**31 - 1, shape=pb.SIGNAL_SHAPE_PER_JOINT)])),
        ("summary", summary(samples=0))],
    # A broken stream: a summary claiming 10^9 samples after 500.
    "lying_summary": lambda: [("header", header()), *samples(EXPECTED),
                              ("summary", summary(samples=10**9))],
    # A broken stream: a chunk whose q column lacks values.
    "missing_values": lambda: [("header", header()), ("chunk", _short_chunk()),
                               *samples(EXPECTED)[1:], ("summary", summary())],
    # A broken stream: a signal name holding a newline and a spreadsheet formula.
    "hostile_name": lambda: [("header", header(signals=[
        pb.SignalInfo(name="t", width=1, shape=pb.SIGNAL_SHAPE_SCALAR),
        pb.SignalInfo(name='q\n"=cmd|\' /C calc\'!A0', width=DOF,
                      shape=pb.SIGNAL_SHAPE_PER_JOINT)])), ("summary", summary(samples=0))],
    # A broken stream: the summary first, then the header and the samples.
    "summary_first": lambda: [("summary", summary()), ("header", header()), *samples(EXPECTED)],
    # A broken stream: a header and every sample, then the call ends OK without a summary.
    "no_summary": lambda: [("header", header()), *samples(EXPECTED)],
    # An early end: the server shuts down mid-run: it sends what it recorded and the summary
    # (cancelled), then the call ends UNAVAILABLE.
    "shutdown": lambda: [("header", header()), *samples(300),
                         ("summary", summary(300, pb.END_REASON_CANCELLED,
                                             "cancelled: the server is shutting down")),
                         ("abort", (grpc.StatusCode.UNAVAILABLE, "the server is shutting down"))],
    # An early end: the call ends without a summary after 300 samples, with each of the codes a
    # client must keep its samples on.
    "cut_unavailable": lambda: _cut(grpc.StatusCode.UNAVAILABLE, "connection reset"),
    "cut_cancelled": lambda: _cut(grpc.StatusCode.CANCELLED, "cancelled by the server"),
    "cut_deadline": lambda: _cut(grpc.StatusCode.DEADLINE_EXCEEDED, "deadline exceeded"),
    # The call ends UNAVAILABLE right after the header (a summary-only run's too).
    "cut_after_header": lambda: [("header", header()),
                                 ("abort", (grpc.StatusCode.UNAVAILABLE, "connection reset"))],
    # A Compare stream that tags its run with a label the request did not ask for: a path out
    # of the CLI's --out (DIR/<label>/trajectory.csv).
    "stray_label": lambda: [("label", "../stray"), ("header", header()), *samples(EXPECTED),
                            ("summary", summary())],
    # Not hostile: a summary-only run that computes for SLOW_SUMMARY_S between its header and its
    # summary (a client's shorter idle timeout must not end it).
    "summary_only_slow": lambda: [("header", header()), ("pause", SLOW_SUMMARY_S),
                                  ("summary", summary())],
}


def _short_chunk():
    c = chunk(0)
    del c.columns[1].values[-50:]
    return c


def _cut(code, details):
    return [("header", header()), *samples(300), ("abort", (code, details))]


def _sweep_result(run, **summary_fields):
    """The result of a Sweep run: a summary-only run's header and completed summary."""
    result = pb.SweepResponse(point=run.point, variant=run.variant, key=run.key,
                              coordinates=run.coordinates, header=header(),
                              summary=summary(samples=EXPECTED))
    for field, value in summary_fields.items():
        if field == "metrics":
            result.summary.metrics.update(value)
        else:
            setattr(result.summary, field, value)
    return result


# Sweep behaviours (the study command): the base request's preset names one; each gives the
# results of the call's runs, in order.
SWEEP_BEHAVIOURS = {
    "sweep_good": lambda runs: [_sweep_result(r) for r in runs],
    # A metric that is not finite (the proto promises finite metrics).
    "sweep_nan": lambda runs: [_sweep_result(runs[0], metrics={"rms_e": float("nan")})],
    # A result of a point the call did not ask for.
    "sweep_stray": lambda runs: [_sweep_result(pb.SweepRun(point=999, variant=runs[0].variant))],
    # The first run's result twice.
    "sweep_twice": lambda runs: [_sweep_result(runs[0]), _sweep_result(runs[0])],
}


class CallRecord:
    """One call as the fake saw it."""

    def __init__(self, behaviour):
        self.behaviour = behaviour
        self.sent = 0               # messages written
        self.chunks = 0             # chunks among them
        self.cancelled = False      # the client cancelled the call (or went away)
        self.gave_up = False        # a cap ended an endless or silent behaviour
        self.done = threading.Event()


class _Service(rpc.ArmBenchServicer):
    def __init__(self, server):
        self._server = server

    def ListPresets(self, request, context):
        response = pb.ListPresetsResponse()
        for name in [*BEHAVIOURS, *SWEEP_BEHAVIOURS]:
            preset = response.presets.add(name=name, description="fake")
            preset.scenario.options.dt = 0.001
        return response

    def Simulate(self, request, context):
        yield from self._play(request.preset, context, pb.SimulateResponse, None)

    def Compare(self, request, context):
        for run in request.runs[:1]:
            yield from self._play(request.preset, context, pb.CompareResponse, run.label)

    def Sweep(self, request, context):
        behaviour = request.runs[0].request.preset
        record = CallRecord(behaviour)
        self._server.calls.append(record)
        context.add_callback(record.done.set)
        for result in SWEEP_BEHAVIOURS[behaviour](list(request.runs)):
            yield result
            record.sent += 1

    def Control(self, request_iterator, context):
        start = next(request_iterator).start
        yield from self._play(start.preset, context, pb.ControlResponse, None)

    def _play(self, behaviour, context, response_type, label):
        record = CallRecord(behaviour)
        self._server.calls.append(record)
        ended_here = [False]  # the fake ended the call (not the client)

        def on_end():  # gRPC calls it once the call is over, however it ended
            record.cancelled = not ended_here[0]
            record.done.set()

        context.add_callback(on_end)
        ended = threading.Event()
        context.add_callback(ended.set)
        for kind, message in BEHAVIOURS[behaviour]():
            if kind == "label":
                label = message
                continue
            if kind == "pause":
                if ended.wait(message):
                    return  # the client gave up
                continue
            if kind == "abort":
                ended_here[0] = True
                context.abort(*message)
            if kind == "silence":
                record.gave_up = not ended.wait(CAP_WAIT_S)
                ended_here[0] = record.gave_up
                return
            if kind == "endless":
                first = EXPECTED
                while context.is_active():
                    if record.chunks >= CAP_CHUNKS:
                        record.gave_up = ended_here[0] = True
                        return
                    yield self._tagged(response_type, label, "chunk", chunk(first))
                    record.sent += 1
                    record.chunks += 1
                    first += CHUNK
                return
            yield self._tagged(response_type, label, kind, message)
            record.sent += 1
            record.chunks += kind == "chunk"
        ended_here[0] = True

    @staticmethod
    def _tagged(response_type, label, kind, message):
        response = response_type()
        if label is not None:
            response.label = label
        getattr(response, kind).CopyFrom(message)
        return response


class FakeServer:
    """The fake on 127.0.0.1 (a free port): `target` for the clients, `calls` its record."""

    def __init__(self):
        self.calls = []
        self._grpc = grpc.server(futures.ThreadPoolExecutor(max_workers=8))
        rpc.add_ArmBenchServicer_to_server(_Service(self), self._grpc)
        self.port = self._grpc.add_insecure_port("127.0.0.1:0")
        self.target = f"127.0.0.1:{self.port}"
        self._grpc.start()

    def last_call(self, timeout=30):
        """The latest call, once the fake is done with it."""
        record = self.calls[-1]
        assert record.done.wait(timeout), f"the fake's {record.behaviour} call did not end"
        return record

    def stop(self):
        self._grpc.stop(grace=None)
