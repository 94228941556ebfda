"""A Run on disk and back: run.save(path) and armbench.load(path), by the file's suffix.

    .npz        numpy, always
    .mat        MATLAB (scipy.io; Debian's python3-scipy), the variables of the CLI's
                `--export mat` (one per signal, samples × width; `metrics` and `scenario` as
                structs) plus the run's header and summary for load()
    .h5 .hdf5   HDF5 (h5py; Debian's python3-h5py): groups signals/ and tail/, metrics/

Every format keeps the RunHeader and RunSummary as their serialized messages, so a loaded Run
has what the streamed one had: signals, tail, units, metrics, metric_info, scenario, reason.
"""
import os

import numpy as np

from armbench.v1 import armbench_pb2 as pb

FORMATS = {".npz": "numpy", ".mat": "MATLAB (scipy.io)", ".h5": "HDF5 (h5py)",
           ".hdf5": "HDF5 (h5py)"}


def _suffix(path):
    suffix = os.path.splitext(str(path))[1].lower()
    if suffix not in FORMATS:
        known = ", ".join(f"{s} ({f})" for s, f in FORMATS.items())
        raise ValueError(f"{path}: unknown file type {suffix or '(no suffix)'!r}; known: {known}")
    return suffix


def _needs(module, package, suffix):
    try:
        return __import__(module, fromlist=["_"])
    except ImportError:
        raise ImportError(f"{suffix} files need {module} (Debian: {package}); .npz needs "
                          "nothing more") from None


def _message_bytes(message):
    return np.frombuffer(message.SerializeToString(deterministic=True), dtype=np.uint8)


def _text(value):
    return value.item() if isinstance(value, np.ndarray) and value.shape == () else str(value)


def save(run, path):
    """Writes `run` (a complete Run, or what arrived of one) to `path` by its suffix."""
    if run.header is None or run.summary is None:
        raise ValueError("save: the run has no header or summary (nothing arrived)")
    suffix = _suffix(path)
    if suffix == ".npz":
        arrays = {"header": _message_bytes(run.header), "summary": _message_bytes(run.summary),
                  "label": np.array(run.label), "stream": np.array(run.stream),
                  "stream_error": np.array(run.stream_error)}
        arrays.update({f"signals.{name}": values for name, values in run.signals.items()})
        arrays.update({f"tail.{name}": values for name, values in run.tail.items()})
        np.savez_compressed(path, **arrays)
    elif suffix == ".mat":
        io = _needs("scipy.io", "python3-scipy", suffix)
        variables = {name: values for name, values in run.signals.items()}
        others = {"metrics", "scenario", "armbench_header", "armbench_summary", "armbench_label",
                  "armbench_stream", "armbench_stream_error"} | {f"tail_{n}" for n in run.tail}
        clash = sorted(set(variables) & others)
        if clash:
            raise ValueError(f"{path}: the signals {', '.join(clash)} would overwrite the file's "
                             "own variables of that name; save as .npz or .h5")
        variables.update({
            "metrics": run.metrics,
            "scenario": _mat_safe(run.scenario),
            "armbench_header": _message_bytes(run.header),
            "armbench_summary": _message_bytes(run.summary),
            "armbench_label": run.label, "armbench_stream": run.stream,
            "armbench_stream_error": run.stream_error,
        })
        variables.update({f"tail_{name}": values for name, values in run.tail.items()})
        io.savemat(path, variables, do_compression=True, oned_as="column")
    else:
        h5py = _needs("h5py", "python3-h5py", suffix)
        with h5py.File(path, "w") as f:
            f.create_dataset("header", data=np.void(run.header.SerializeToString()))
            f.create_dataset("summary", data=np.void(run.summary.SerializeToString()))
            f.attrs.update(label=run.label, stream=run.stream, stream_error=run.stream_error)
            for group, arrays in (("signals", run.signals), ("tail", run.tail)):
                g = f.create_group(group)
                for name, values in arrays.items():
                    g.create_dataset(name, data=values)
            metrics = f.create_group("metrics")
            for name, value in run.metrics.items():
                metrics.create_dataset(name, data=value)


def _mat_safe(value):
    """A scenario dict for savemat: lists of numbers as double vectors, other lists as cell
    arrays (savemat's struct fields take dicts, numbers, strings and arrays)."""
    if isinstance(value, dict):
        return {k: _mat_safe(v) for k, v in value.items()}
    if isinstance(value, list):
        if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
            return np.array(value, dtype=np.float64)
        return np.array([_mat_safe(v) for v in value], dtype=object)
    return value


def load(path):
    """The Run saved at `path` (run.save): header, summary, signals and tail as they were."""
    from armbench.client import Run  # the client imports this module

    suffix = _suffix(path)
    if suffix == ".npz":
        with np.load(path, allow_pickle=False) as f:
            header, summary = f["header"].tobytes(), f["summary"].tobytes()
            label, stream, error = (_text(f[k]) for k in ("label", "stream", "stream_error"))
            signals = {k.removeprefix("signals."): f[k] for k in f.files if k.startswith("signals.")}
            tail = {k.removeprefix("tail."): f[k] for k in f.files if k.startswith("tail.")}
    elif suffix == ".mat":
        io = _needs("scipy.io", "python3-scipy", suffix)
        f = io.loadmat(path, squeeze_me=False, chars_as_strings=True)
        if "armbench_header" not in f:
            raise ValueError(f"{path}: no armbench_header variable: not a file run.save wrote "
                             "(the CLI's trajectory.mat is read with scipy.io.loadmat)")
        header = f["armbench_header"].astype(np.uint8).tobytes()
        summary = f["armbench_summary"].astype(np.uint8).tobytes()
        label, stream, error = ("".join(f[k].ravel().tolist()) if f[k].size else ""
                                for k in ("armbench_label", "armbench_stream",
                                          "armbench_stream_error"))
        names = [s.name for s in pb.RunHeader.FromString(header).signals]
        signals = {name: np.asarray(f[name], dtype=np.float64) for name in names}
        tail = {name: np.asarray(f[f"tail_{name}"], dtype=np.float64) for name in names}
    else:
        h5py = _needs("h5py", "python3-h5py", suffix)
        with h5py.File(path, "r") as f:
            header, summary = f["header"][()].tobytes(), f["summary"][()].tobytes()
            label, stream, error = (str(f.attrs[k]) for k in ("label", "stream", "stream_error"))
            signals = {name: f["signals"][name][()] for name in f["signals"]}
            tail = {name: f["tail"][name][()] for name in f["tail"]}
    run = Run(label)
    run.header = pb.RunHeader.FromString(header)
    run.summary = pb.RunSummary.FromString(summary)
    run.stream, run.stream_error = stream, error
    for signal in run.header.signals:
        # A width-m signal of no samples reads back as 0 × 0 from MATLAB: keep its shape.
        run.signals[signal.name] = np.asarray(signals[signal.name]).reshape(-1, signal.width)
        run.tail[signal.name] = np.asarray(tail[signal.name]).reshape(-1, signal.width)
    return run
