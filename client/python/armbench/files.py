"""A Run on disk and back: run.save(path) and armbench.load(path), by the file's suffix.

    .npz        numpy, always
    .mat        MATLAB (scipy.io; Debian's python3-scipy), the variables of the CLI's
                `--export mat` (one per signal, samples × width; `metrics`, `units`,
                `divergence_tail` and `scenario` as structs, the same values) plus the run's
                header and summary for load()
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
        others = {"metrics", "units", "divergence_tail", "scenario", "armbench_header",
                  "armbench_summary", "armbench_label", "armbench_stream",
                  "armbench_stream_error"}
        clash = sorted(set(variables) & others)
        if clash:
            raise ValueError(f"{path}: the signals {', '.join(clash)} would overwrite the file's "
                             "own variables of that name; save as .npz or .h5")
        variables.update({
            # As the CLI's trajectory.mat: every metric of the header (NaN: not computed).
            "metrics": {m.name: run.summary.metrics.get(m.name, np.nan)
                        for m in run.header.metrics},
            "units": run.units,
            "divergence_tail": dict(run.tail),
            "scenario": _mat_tree(run.header.scenario),
            "armbench_header": _message_bytes(run.header),
            "armbench_summary": _message_bytes(run.summary),
            "armbench_label": run.label, "armbench_stream": run.stream,
            "armbench_stream_error": run.stream_error,
        })
        # Uncompressed, as the CLI writes it (docs/performance.md: zlib cost more than the run).
        io.savemat(path, variables, do_compression=False, oned_as="column",
                   long_field_names=True)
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


def _mat_tree(message):
    """A message as the CLI's trajectory.mat writes it (client/trajectory_mat.cc): every field
    a resolved message holds (scalars always, a message, optional or oneof member when set),
    numbers as doubles, enums by name, repeated numbers as a 1×n row, other repeated fields as a
    1×n cell array."""
    from google.protobuf.descriptor import FieldDescriptor as F

    def value(field, v):
        if field.type == F.TYPE_MESSAGE:
            return _mat_tree(v)
        if field.type == F.TYPE_ENUM:
            return field.enum_type.values_by_number[v].name
        if field.type == F.TYPE_BOOL:
            return np.array([[v]], dtype=bool)
        if field.type in (F.TYPE_STRING, F.TYPE_BYTES):
            return v
        return float(v)

    tree = {}
    for field in message.DESCRIPTOR.fields:
        if field.message_type is not None and field.message_type.GetOptions().map_entry:
            # A map is its entries, {key, value} structs, by key (as the reflection of the C++
            # writer lists them once sorted).
            entry = field.message_type.fields_by_name["value"]
            items = sorted(getattr(message, field.name).items())
            cell = np.empty((1, len(items)), dtype=object)
            for i, (key, item) in enumerate(items):
                cell[0, i] = {"key": key, "value": value(entry, item)}
            tree[field.name] = cell
        elif field.label == F.LABEL_REPEATED:
            items = getattr(message, field.name)
            if field.type in (F.TYPE_MESSAGE, F.TYPE_ENUM, F.TYPE_BOOL, F.TYPE_STRING,
                              F.TYPE_BYTES):
                cell = np.empty((1, len(items)), dtype=object)
                for i, item in enumerate(items):
                    cell[0, i] = value(field, item)
                tree[field.name] = cell
            else:
                tree[field.name] = np.array([[float(v) for v in items]]).reshape(1, -1)
        elif not field.has_presence or message.HasField(field.name):
            tree[field.name] = value(field, getattr(message, field.name))
    return tree


def load(path):
    """The Run saved at `path` (run.save, or the CLI's `--export mat`: trajectory.mat):
    header, summary, signals and tail as they were."""
    from armbench.client import Run  # the client imports this module

    suffix = _suffix(path)
    if suffix == ".npz":
        with np.load(path, allow_pickle=False) as f:
            header, summary = f["header"].tobytes(), f["summary"].tobytes()
            label, stream, error = (_text(f[k]) for k in ("label", "stream", "stream_error"))
            signals = {k.removeprefix("signals."): f[k] for k in f.files
                       if k.startswith("signals.")}
            tail = {k.removeprefix("tail."): f[k] for k in f.files if k.startswith("tail.")}
    elif suffix == ".mat":
        io = _needs("scipy.io", "python3-scipy", suffix)
        f = io.loadmat(path, squeeze_me=False, chars_as_strings=True)
        if "armbench_header" not in f:
            raise ValueError(f"{path}: no armbench_header variable: not a file run.save or "
                             "the CLI's --export mat wrote (scipy.io.loadmat reads any)")
        header = f["armbench_header"].astype(np.uint8).tobytes()
        summary = f["armbench_summary"].astype(np.uint8).tobytes()
        label, stream, error = ("".join(f[k].ravel().tolist()) if f[k].size else ""
                                for k in ("armbench_label", "armbench_stream",
                                          "armbench_stream_error"))
        names = [s.name for s in pb.RunHeader.FromString(header).signals]
        signals = {name: np.asarray(f[name], dtype=np.float64) for name in names}
        tail = {name: np.asarray(f["divergence_tail"][name][0, 0], dtype=np.float64)
                for name in names}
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
