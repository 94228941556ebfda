#!/usr/bin/env python3
"""Both clients against a hostile server (a broken stream, a server that ends early): the fake of
tests/client/fake_server.py plays each behaviour on a loopback port; for each, a test of the CLI
(`armbench run`, `compare` or `bench`: exit status, message, the files it writes, bounded) and a
test of the Python module (ArmbenchError, `.run`, bounded).

    hostile_server_test.py ARMBENCH_BINARY [unittest arguments]
"""
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import unittest

ARMBENCH = sys.argv.pop(1)

import armbench  # noqa: E402
from fake_server import CAP_CHUNKS, EXPECTED, SLOW_SUMMARY_S, FakeServer  # noqa: E402

# A bound on the CLI's and this process's memory: the endless and wide streams grew them to
# gigabytes before the clients checked the stream.
MAX_RSS_MB = 300
# The idle timeout of the tests that need one: long enough that a loaded machine (a sanitizer
# build's CLI, ctest -j2) sends the header before it, a third of the slow summary-only run.
IDLE_S = SLOW_SUMMARY_S / 3


def max_rss_mb(who):
    return resource.getrusage(who).ru_maxrss / 1024


class Fake:
    server = None

    @classmethod
    def setUpClass(cls):
        cls.server = FakeServer()

    @classmethod
    def tearDownClass(cls):
        cls.server.stop()

    def assertStoppedByTheClient(self):
        """The fake's last call ended because the client cancelled it, not at the fake's cap."""
        call = self.server.last_call()
        self.assertTrue(call.cancelled, f"{call.behaviour}: the client did not cancel the call")
        self.assertFalse(call.gave_up, f"{call.behaviour}: the fake gave up (the client waited)")
        return call


class Cli(Fake, unittest.TestCase):
    """`armbench` against the fake: the exit status, the one-line message, the files."""

    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="armbench_hostile_")
        self.out = os.path.join(self.dir, "out")

    def tearDown(self):
        shutil.rmtree(self.dir)

    def run_cli(self, *args, flags=()):
        result = subprocess.run([ARMBENCH, "--server", self.server.target, *flags, *args],
                                capture_output=True, text=True, timeout=120)
        self.assertNotIn("terminate", result.stderr)
        return result

    def run_preset(self, behaviour, *flags):
        return self.run_cli("run", "--preset", behaviour, "--out", self.out, "--no-plots",
                            "--no-progress", flags=flags)

    def expect_failure(self, result, code, text):
        self.assertEqual(result.returncode, code, result.stderr)
        lines = result.stderr.splitlines()
        self.assertEqual(len(lines), 1, result.stderr)
        self.assertTrue(lines[0].startswith("armbench: "), result.stderr)
        self.assertIn(text, lines[0])

    def manifest(self):
        with open(os.path.join(self.out, "manifest.json"), encoding="utf-8") as f:
            return sorted(json.load(f)["files"])

    def summary(self):
        with open(os.path.join(self.out, "summary.json"), encoding="utf-8") as f:
            return json.load(f)

    def csv(self):
        """(header line, data rows) of trajectory.csv."""
        with open(os.path.join(self.out, "trajectory.csv"), encoding="utf-8") as f:
            lines = f.read().splitlines()
        return lines[0], lines[1:]

    def expect_rejected_run(self, rows, stream_error):
        """What a stream rejected after its header leaves: the samples that arrived, a summary
        of the client's saying the stream was rejected, and the manifest."""
        self.assertEqual(self.manifest(), ["summary.json", "trajectory.csv"])
        header, data = self.csv()
        self.assertEqual(header, "t,q1,q2,u1,u2")
        self.assertEqual(len(data), rows)
        summary = self.summary()
        self.assertEqual(summary["stream"], "rejected")
        self.assertIn(stream_error, summary["stream_error"])
        self.assertEqual(summary["end_reason"], "cancelled")
        self.assertEqual(summary["samples"], rows)
        self.assertEqual(summary["metrics"], {})

    def expect_nothing_recorded(self, stream_error):
        """A stream rejected at its first message: only a summary.json that says so."""
        self.assertEqual(self.manifest(), ["summary.json"])
        self.assertFalse(os.path.exists(os.path.join(self.out, "trajectory.csv")))
        summary = self.summary()
        self.assertEqual(summary, {"stream": "rejected", "stream_error": summary["stream_error"]})
        self.assertIn(stream_error, summary["stream_error"])

    def test_a_well_formed_stream_completes(self):
        result = self.run_preset("good")
        self.assertEqual(result.returncode, 0, result.stderr)
        self.assertEqual(len(self.csv()[1]), EXPECTED)
        self.assertEqual(self.summary()["stream"], "complete")
        self.assertEqual(self.summary()["end_reason"], "completed")

    def test_an_endless_stream_stops_at_the_headers_expected_count(self):
        result = self.run_preset("endless")
        self.expect_failure(result, 8, "the server sent a chunk of the run with samples 500..599,"
                                       " past the header's 500 expected samples; what arrived is"
                                       f" in {self.out} (500 samples; summary.json says the"
                                       " stream was rejected)")
        self.expect_rejected_run(EXPECTED, "past the header's 500 expected samples")
        call = self.assertStoppedByTheClient()
        self.assertLess(call.chunks, CAP_CHUNKS)
        self.assertLess(os.path.getsize(os.path.join(self.out, "trajectory.csv")), 20_000)
        self.assertLess(max_rss_mb(resource.RUSAGE_CHILDREN), MAX_RSS_MB)

    def test_a_header_then_silence_ends_at_the_idle_timeout(self):
        result = self.run_preset("silent", "--idle-timeout", f"{IDLE_S:g}")
        self.expect_failure(result, 8, f"the server sent nothing for {IDLE_S:g} s after the "
                                       "header of the run (--idle-timeout)")
        self.expect_rejected_run(0, f"the server sent nothing for {IDLE_S:g} s")
        self.assertStoppedByTheClient()

    def test_a_signal_width_of_2_to_the_31_is_refused_before_any_allocation(self):
        result = self.run_preset("wide")
        self.expect_failure(result, 8, "the server sent a header of the run whose signal 'q' has"
                                       " width 2147483647 (a per-joint signal's is the dof, 2)")
        self.expect_nothing_recorded("width 2147483647")
        self.assertLess(max_rss_mb(resource.RUSAGE_CHILDREN), MAX_RSS_MB)

    def test_a_summary_claiming_more_samples_than_arrived_is_not_a_completed_run(self):
        result = self.run_preset("lying_summary")
        self.expect_failure(result, 8, "the server sent a summary of the run counting 1000000000 "
                                       "samples after 500 arrived")
        self.expect_rejected_run(EXPECTED, "counting 1000000000 samples after 500 arrived")

    def test_a_chunk_missing_values_is_refused(self):
        result = self.run_preset("missing_values")
        self.expect_failure(result, 8, "the server sent a chunk of the run whose column 'q' has "
                                       "150 values, not 100 samples × width 2")
        self.expect_rejected_run(0, "whose column 'q' has 150 values")

    def test_a_signal_name_that_would_break_the_csv_header_is_refused(self):
        result = self.run_preset("hostile_name")
        self.expect_failure(result, 8, "the server sent a header of the run naming a signal "
                                       "\"q\\n\\\"=cmd|\\' /C calc\\'!A0\"")
        self.expect_nothing_recorded("naming a signal")

    def test_a_summary_first_is_refused(self):
        result = self.run_preset("summary_first")
        self.expect_failure(result, 8, "the server sent a summary of the run before its header")
        self.expect_nothing_recorded("before its header")

    def test_a_stream_without_its_summary_is_refused_and_keeps_its_samples(self):
        result = self.run_preset("no_summary")
        self.expect_failure(result, 8, "the server sent no summary of the run before it ended "
                                       "the stream (after 500 of 500 samples)")
        self.expect_rejected_run(EXPECTED, "no summary of the run")

    def test_a_server_shutting_down_leaves_its_summary_and_the_samples(self):
        result = self.run_preset("shutdown")
        self.expect_failure(result, 5, "server unavailable at 127.0.0.1:")
        self.assertIn(f"the server is shutting down; what arrived is in {self.out} (300 samples "
                      "and the server's summary)", result.stderr)
        self.assertEqual(self.manifest(), ["summary.json", "trajectory.csv"])
        self.assertEqual(len(self.csv()[1]), 300)
        summary = self.summary()
        self.assertEqual((summary["stream"], summary["end_reason"], summary["samples"]),
                         ("complete", "cancelled", 300))
        self.assertEqual(summary["detail"], "cancelled: the server is shutting down")

    def test_a_call_cut_off_after_the_header_keeps_what_arrived(self):
        for behaviour, code, text in (("cut_unavailable", 5, "server unavailable at"),
                                      ("cut_cancelled", 7, "cancelled: cancelled by the server"),
                                      ("cut_deadline", 6, "deadline exceeded: deadline exceeded")):
            with self.subTest(behaviour):
                result = self.run_preset(behaviour)
                self.expect_failure(result, code, text)
                self.assertIn(f"what arrived is in {self.out} (300 samples; summary.json says the"
                              " stream was cut off)", result.stderr)
                self.assertEqual(self.manifest(), ["summary.json", "trajectory.csv"])
                self.assertEqual(len(self.csv()[1]), 300)
                summary = self.summary()
                self.assertEqual((summary["stream"], summary["end_reason"], summary["samples"],
                                  summary["end_time"]), ("cut off", "cancelled", 300, 0.299))
                self.assertIn("the stream was cut off (", summary["detail"])

    def test_compare_refuses_a_run_it_did_not_ask_for(self):
        result = self.run_cli("compare", "--preset", "stray_label", "--controllers", "pd",
                              "--out", self.out, "--no-plots", "--no-progress")
        self.expect_failure(result, 8, "the server sent a header of run \"../stray\", which "
                                       "was not asked for (runs: pd)")
        self.expect_nothing_recorded("which was not asked for")
        self.assertFalse(os.path.exists(os.path.join(self.dir, "stray")))

    def test_compare_keeps_what_arrived_of_an_endless_run(self):
        result = self.run_cli("compare", "--preset", "endless", "--controllers", "pd",
                              "--out", self.out, "--no-plots", "--no-progress")
        self.expect_failure(result, 8, "the server sent a chunk of run 'pd' with samples "
                                       "500..599, past the header's 500 expected samples")
        self.assertEqual(self.manifest(), ["pd/trajectory.csv", "summary.json"])
        summary = self.summary()
        self.assertEqual(summary["stream"], "rejected")
        self.assertEqual((summary["runs"]["pd"]["stream"], summary["runs"]["pd"]["samples"]),
                         ("rejected", EXPECTED))
        self.assertStoppedByTheClient()

    def test_a_summary_only_run_computing_longer_than_the_idle_timeout_is_not_given_up(self):
        suite = os.path.join(self.dir, "suite.yaml")
        with open(suite, "w", encoding="utf-8") as f:
            f.write("name: slow\ncases:\n  - name: slow\n    preset: summary_only_slow\n"
                    "    controllers: [pd]\n    expect: [pd.rms_e > 0]\n")
        # The fake computes 3 idle timeouts between the header and the summary.
        result = self.run_cli("bench", suite, "--no-progress",
                              flags=("--idle-timeout", f"{IDLE_S:g}"))
        self.assertEqual(result.returncode, 0, result.stdout + result.stderr)
        self.assertIn("PASS  pd.rms_e > 0", result.stdout)
        self.assertFalse(self.server.last_call().cancelled)

    def test_a_bench_case_that_could_not_run_exits_as_its_failure(self):
        suite = os.path.join(self.dir, "suite.yaml")
        with open(suite, "w", encoding="utf-8") as f:
            f.write("name: cut\ncases:\n  - name: cut\n    preset: cut_after_header\n"
                    "    controllers: [pd]\n    expect: [pd.rms_e > 0]\n")
        result = self.run_cli("bench", suite, "--no-progress")
        self.assertEqual(result.returncode, 5, result.stdout + result.stderr)
        self.assertIn("ERROR server unavailable at", result.stdout)

    def run_study(self, behaviour):
        spec = os.path.join(self.dir, "study.yaml")
        with open(spec, "w", encoding="utf-8") as f:
            f.write(f"name: fake\nbase: {{preset: {behaviour}}}\n"
                    "axes:\n  - {name: k, paths: [controller.pd.kp], values: [1, 2]}\n"
                    "variants:\n  - {label: pd, controller: {pd: {}}}\n")
        # One call with both runs, so the fake's misbehaviour meets the first.
        return self.run_cli("study", spec, "--out", self.out, "--runs-per-call", "2",
                            "--parallel", "1", "--no-plots", "--no-progress")

    def study_rows(self):
        with open(os.path.join(self.out, "results.csv"), encoding="utf-8") as f:
            return f.read().splitlines()[1:]

    def test_a_study_records_well_formed_results(self):
        result = self.run_study("sweep_good")
        self.assertEqual(result.returncode, 0, result.stderr)
        self.assertEqual(len(self.study_rows()), 2)

    def test_a_study_refuses_a_result_that_breaks_the_contract(self):
        for behaviour, text in (
                ("sweep_nan", "the server sent a summary of point 0 (\"pd\") whose metric "
                              "'rms_e' is nan (must be finite)"),
                ("sweep_stray", "the server sent a result of point 999 (\"pd\"), which the call"
                                " did not ask for"),
                ("sweep_twice", "the server sent a second result of point 0 (\"pd\")")):
            with self.subTest(behaviour):
                result = self.run_study(behaviour)
                self.expect_failure(result, 8, text)
                # What was recorded before stays (a rerun resumes from it).
                self.assertIn(f"runs are done in {self.out}; rerun to resume", result.stderr)
                self.assertEqual(len(self.study_rows()), 1 if behaviour == "sweep_twice" else 0)


class Python(Fake, unittest.TestCase):
    """armbench.Client against the fake: the error, what `.run` holds."""

    def setUp(self):
        self.client = armbench.Client(self.server.target)
        self.impatient = armbench.Client(self.server.target, idle_timeout=IDLE_S)

    def tearDown(self):
        self.client.close()
        self.impatient.close()

    def expect_error(self, call, code, text):
        with self.assertRaises(armbench.ArmbenchError) as caught:
            call()
        error = caught.exception
        self.assertEqual(error.code, code, error)
        self.assertIn(text, error.details)
        return error

    def simulate_error(self, behaviour, code, text):
        return self.expect_error(lambda: self.client.simulate(preset=behaviour), code, text)

    def expect_kept(self, error, rows, stream):
        run = error.run
        self.assertIsNotNone(run)
        self.assertEqual(error.runs, {"": run})
        self.assertEqual(run.reason, "cancelled")
        self.assertEqual(run.stream, stream)
        self.assertEqual(run.stream_error, error.details)
        self.assertEqual(run.metrics, {})
        for signal in run.header.signals:
            self.assertEqual(run[signal.name].shape, (rows, signal.width), signal.name)
        self.assertEqual(run.summary.samples, rows)

    def test_a_well_formed_stream_completes(self):
        run = self.client.simulate(preset="good")
        self.assertEqual((run.reason, run.stream, run["q"].shape), ("completed", "complete",
                                                                    (EXPECTED, 2)))

    def test_an_endless_stream_stops_at_the_headers_expected_count(self):
        error = self.simulate_error("endless", "DATA_LOSS",
                                    "the server sent a chunk of the run with samples 500..599, "
                                    "past the header's 500 expected samples")
        self.expect_kept(error, EXPECTED, "rejected")
        call = self.assertStoppedByTheClient()
        self.assertLess(call.chunks, CAP_CHUNKS)
        self.assertLess(max_rss_mb(resource.RUSAGE_SELF), MAX_RSS_MB)

    def test_a_header_then_silence_ends_at_the_idle_timeout(self):
        error = self.expect_error(lambda: self.impatient.simulate(preset="silent"), "DATA_LOSS",
                                  f"the server sent nothing for {IDLE_S:g} s after the header of "
                                  "the run (idle_timeout)")
        self.expect_kept(error, 0, "rejected")
        self.assertStoppedByTheClient()

    def test_a_signal_width_of_2_to_the_31_is_refused(self):
        error = self.simulate_error("wide", "DATA_LOSS",
                                    "the server sent a header of the run whose signal 'q' has "
                                    "width 2147483647 (a per-joint signal's is the dof, 2)")
        self.assertIsNone(error.run)
        self.assertEqual(error.runs, {})

    def test_a_summary_claiming_more_samples_than_arrived_is_refused(self):
        error = self.simulate_error("lying_summary", "DATA_LOSS",
                                    "the server sent a summary of the run counting 1000000000 "
                                    "samples after 500 arrived")
        self.expect_kept(error, EXPECTED, "rejected")

    def test_a_chunk_missing_values_is_refused(self):
        error = self.simulate_error("missing_values", "DATA_LOSS",
                                    "the server sent a chunk of the run whose column 'q' has 150 "
                                    "values, not 100 samples × width 2")
        self.expect_kept(error, 0, "rejected")

    def test_a_signal_name_with_a_newline_and_a_formula_is_refused(self):
        error = self.simulate_error("hostile_name", "DATA_LOSS",
                                    "the server sent a header of the run naming a signal "
                                    "\"q\\n\\\"=cmd|\\' /C calc\\'!A0\"")
        self.assertNotIn("\n", error.details)
        self.assertIsNone(error.run)

    def test_a_summary_first_is_refused(self):
        error = self.simulate_error("summary_first", "DATA_LOSS",
                                    "the server sent a summary of the run before its header")
        self.assertIsNone(error.run)

    def test_a_stream_without_its_summary_is_refused_and_keeps_its_samples(self):
        error = self.simulate_error("no_summary", "DATA_LOSS",
                                    "the server sent no summary of the run before it ended the "
                                    "stream (after 500 of 500 samples)")
        self.expect_kept(error, EXPECTED, "rejected")

    def test_a_server_shutting_down_leaves_its_summary_and_the_samples(self):
        error = self.simulate_error("shutdown", "UNAVAILABLE", "the server is shutting down")
        run = error.run
        self.assertEqual((run.reason, run.stream, run.summary.samples, run["t"].shape),
                         ("cancelled", "complete", 300, (300, 1)))
        self.assertEqual(run.summary.detail, "cancelled: the server is shutting down")

    def test_a_call_cut_off_after_the_header_keeps_what_arrived(self):
        for behaviour, code in (("cut_unavailable", "UNAVAILABLE"),
                                ("cut_cancelled", "CANCELLED"),
                                ("cut_deadline", "DEADLINE_EXCEEDED")):
            with self.subTest(behaviour):
                error = self.simulate_error(behaviour, code, "")
                self.expect_kept(error, 300, "cut off")
                self.assertEqual(error.run.summary.end_time, 0.299)
                self.assertEqual(error.run["q"][-1].tolist(), [299.0, 299.0])

    def test_compare_refuses_a_run_it_did_not_ask_for(self):
        error = self.expect_error(lambda: self.client.compare(["pd"], preset="stray_label"),
                                  "DATA_LOSS", "the server sent a header of run \"../stray\", "
                                               "which was not asked for (runs: pd)")
        self.assertEqual(error.runs, {})

    def test_compare_keeps_what_arrived_of_an_endless_run(self):
        error = self.expect_error(lambda: self.client.compare(["pd"], preset="endless"),
                                  "DATA_LOSS", "the server sent a chunk of run 'pd' with samples "
                                               "500..599")
        self.assertEqual(list(error.runs), ["pd"])
        self.assertEqual(error.runs["pd"]["t"].shape, (EXPECTED, 1))
        self.assertStoppedByTheClient()

    def test_a_summary_only_run_computing_longer_than_the_idle_timeout_is_not_given_up(self):
        run = self.impatient.simulate(preset="summary_only_slow", summary_only=True)
        self.assertEqual((run.reason, run.stream), ("completed", "complete"))
        self.assertFalse(self.server.last_call().cancelled)

    def test_a_control_call_that_falls_silent_ends_at_the_idle_timeout(self):
        error = self.expect_error(
            lambda: self.impatient.run_controller(lambda obs: [0.0, 0.0], preset="silent"),
            "DATA_LOSS", f"the server sent nothing for {IDLE_S:g} s after the header of the run "
                         "(idle_timeout)")
        self.expect_kept(error, 0, "rejected")
        self.assertStoppedByTheClient()

    def test_a_control_call_streaming_endlessly_stops_at_the_expected_count(self):
        error = self.expect_error(
            lambda: self.client.run_controller(lambda obs: [0.0, 0.0], preset="endless"),
            "DATA_LOSS", "past the header's 500 expected samples")
        self.expect_kept(error, EXPECTED, "rejected")
        self.assertStoppedByTheClient()

    def test_the_idle_timeout_is_a_number_of_seconds(self):
        for bad in (0, -1, float("nan"), "60"):
            with self.subTest(bad), self.assertRaises(ValueError):
                armbench.Client(self.server.target, idle_timeout=bad)


class PythonStudy(Fake, unittest.TestCase):
    """armbench_study.sweep against the fake: each Sweep result is checked as the CLI checks it."""

    def sweep(self, behaviour):
        import grpc
        from armbench import study as armbench_study
        from armbench.v1 import armbench_pb2 as pb
        base = pb.SimulateRequest(preset=behaviour)
        runs = [pb.SweepRun(point=p, variant="pd", key=f"k{p}", request=base) for p in (0, 1)]
        with grpc.insecure_channel(self.server.target) as channel:
            return list(armbench_study.sweep(channel, runs, concurrency=1, attempts=1))

    def test_well_formed_results_are_returned(self):
        self.assertEqual(sorted(r.point for r in self.sweep("sweep_good")), [0, 1])

    def test_a_result_that_breaks_the_contract_is_refused(self):
        from armbench.stream_check import StreamRejected
        for behaviour, text in (
                ("sweep_nan", "the server sent a summary of point 0 (\"pd\") whose metric "
                              "'rms_e' is nan (must be finite)"),
                ("sweep_stray", "the server sent a result of point 999 (\"pd\"), which the call did "
                                "not ask for"),
                ("sweep_twice", "the server sent a second result of point 0 (\"pd\")")):
            with self.subTest(behaviour), self.assertRaises(StreamRejected) as caught:
                self.sweep(behaviour)
            self.assertIn(text, str(caught.exception))


if __name__ == "__main__":
    unittest.main()
