"""Benchmark (not a test): a 10-minute 1 kHz rig bag replayed into the analysis.

    ./rig python tests/bench/bench_analysis_roundtrip.py [--minutes 10] [--compression zstd|none]
                                                         [--report] [--keep DIR]

The bag holds what the logger records from the graph: PostState, CornerState and
AeroLoad every tick and /clock every 10 ticks, from the physics core's node loop driven
by an ISO 8608 class C road at 50 m/s (so the numbers are a car's, not noise). It is
written with bagio's BagWriter from CDR built in blocks with numpy (the writer's cost,
not rosbags' per-message serialiser, is what the write rate shows).

The round trip runs in a fresh process, as ``rig_report`` does: bagio's BagReader
streams the chunks (``batches``) into ``analysis.BagRecordBuilder``, which keeps only
the columns the analysis needs (about 100 bytes a tick, preallocated from the index
counts), then segments, ride/grip/aero metrics and H1 of sprung and unsprung against the
road; ``--report`` also writes the full report (plots, markdown). Reported: messages
per second read into the arrays, the whole round trip, and the peak memory (peak RSS
of that process above its level after imports, and tracemalloc's peak), against the
bag's size and against reading every column with ``BagReader.arrays()``.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np

RATE_HZ = 1000
DT_NS = 1_000_000_000 // RATE_HZ
BLOCK = 20_000  # ticks serialised at a time (bounded memory while writing)
TOPICS = {"/post_state": "aero_rig_msgs/msg/PostState", "/corner_state": "aero_rig_msgs/msg/CornerState",
          "/aero_load": "aero_rig_msgs/msg/AeroLoad", "/clock": "rosgraph_msgs/msg/Clock"}
ANALYSED = ("/post_state", "/corner_state", "/aero_load")


class Template:
    """CDR payloads of one message type, numeric fields set column-wise (frame_id "")."""

    def __init__(self, store, msgtype: str) -> None:
        from aero_rig_nodes.bagio.layout import Decoder

        self.dec = dec = Decoder(store, msgtype)
        T = store.types
        kwargs = {}
        for name, (_node, detail) in store.fielddefs[msgtype][1]:
            if detail == "std_msgs/msg/Header":
                kwargs[name] = T[detail](stamp=T["builtin_interfaces/msg/Time"](sec=0, nanosec=0), frame_id="")
            elif detail == "builtin_interfaces/msg/Time":
                kwargs[name] = T[detail](sec=0, nanosec=0)
            else:
                kwargs[name] = 0.0 if detail[0].startswith("float") else 0
        self.raw = np.frombuffer(bytes(store.serialize_cdr(T[msgtype](**kwargs), msgtype)), np.uint8)
        if dec.string_at is None:
            self.tail_at, self.tail = None, None
        else:
            after = dec.string_at + 4 + 1  # "" is its NUL
            self.tail_at, self.tail = 4 + after, dec.tails[after & 7]

    def payloads(self, stamp_ns: np.ndarray, fields: dict[str, np.ndarray]) -> list[bytes]:
        n, size = stamp_ns.size, self.raw.size
        if n == 0:
            return []
        block = np.tile(self.raw, n).reshape(n, size)
        head = block[:, 4:4 + self.dec.head.itemsize].copy().view(self.dec.head).reshape(n)
        for name in head.dtype.names:
            if name.endswith(".sec"):
                head[name] = stamp_ns // 1_000_000_000
            elif name.endswith(".nanosec"):
                head[name] = stamp_ns % 1_000_000_000
        block[:, 4:4 + self.dec.head.itemsize] = head.view(np.uint8).reshape(n, -1)
        if self.tail is not None:
            a, b = self.tail_at, self.tail_at + self.tail.itemsize
            tail = block[:, a:b].copy().view(self.tail).reshape(n)
            for name, values in fields.items():
                tail[name] = values
            block[:, a:b] = tail.view(np.uint8).reshape(n, -1)
        data = block.tobytes()
        return [data[i * size:(i + 1) * size] for i in range(n)]


def simulate(minutes: float) -> dict[str, np.ndarray]:
    """The node loop's response to a class C road: road, corner outputs, applied force."""
    from aero_rig_nodes.physics import RigParams, simulate_node_loop
    from aero_rig_nodes.physics.road import RandomRoad

    n = int(minutes * 60 * RATE_HZ)
    surface = RandomRoad("C", 50.0, 7)  # displacement() builds a (samples x 400 lines) matrix: go in blocks
    road = np.concatenate([surface.displacement(np.arange(lo, min(lo + BLOCK, n)) / RATE_HZ)
                           for lo in range(0, n, BLOCK)])
    return {"road": road, "y": simulate_node_loop(RigParams.paper(), road, 1.0 / RATE_HZ)}


def write_bag(path: Path, minutes: float, compression: str) -> dict:
    from aero_rig_nodes.bagio import BagWriter, rig_typestore
    from aero_rig_nodes.physics import RigParams, steady_downforce_N
    from aero_rig_nodes.run import SUMMARY_KEY, RunSummary, decide

    store = rig_typestore()
    sim = simulate(minutes)
    road, y = sim["road"], sim["y"]
    n = road.size
    steady = steady_downforce_N(RigParams.paper().wing)
    t = {topic: Template(store, msgtype) for topic, msgtype in TOPICS.items()}
    clock = store.types["rosgraph_msgs/msg/Clock"]
    count, t0 = 0, time.perf_counter()
    with BagWriter(path, topics=TOPICS, compression=compression) as bag:
        # the recorder's run summary (a passed run: the reader's gate would refuse a bag without one)
        bag.set_custom_data(SUMMARY_KEY, decide(RunSummary(run_id=0, rig="quarter_car", ticks_planned=n,
                                                           ticks_completed=n)).to_json())
        write = bag.write_raw
        for lo in range(0, n + 1, BLOCK):
            k = np.arange(lo, min(lo + BLOCK, n + 1))
            stamp = k * DT_NS
            prev = np.clip(k - 1, 0, None)
            moved = k > 0
            corner = {"seq": k, "road_disp_m": np.where(moved, road[prev], 0.0)}
            for name, col in (("sprung_disp_m", 0), ("unsprung_disp_m", 1), ("sprung_vel_mps", 2),
                              ("unsprung_vel_mps", 3), ("sprung_acc_mps2", 4), ("unsprung_acc_mps2", 5),
                              ("suspension_compression_m", 6), ("tire_compression_m", 7), ("tire_load_change_n", 8),
                              ("tire_load_n", 9), ("aero_force_applied_n", 10)):
                corner[name] = np.where(moved, y[prev, col], 0.0)
            force = np.where(k < n, y[np.clip(k, 0, n - 1), 10], 0.0)
            aero = {"seq": k, "total_force_n": steady + force, "steady_force_n": np.full(k.size, steady),
                    "circulatory_force_n": force, "air_speed_mps": np.full(k.size, 50.0)}
            pk = k[k < n]
            post = t["/post_state"].payloads(pk * DT_NS, {"seq": pk, "displacement_m": road[pk], "command_m": road[pk]})
            corners = t["/corner_state"].payloads(stamp, corner)
            loads = t["/aero_load"].payloads(stamp, aero)
            for i, kk in enumerate(k.tolist()):
                rec = kk * DT_NS + 30_000
                if kk < n:
                    write("/post_state", rec, post[i])
                write("/corner_state", rec + 40_000, corners[i])
                write("/aero_load", rec + 80_000, loads[i])
                count += 2 + (kk < n)
                if kk % 10 == 0:
                    bag.write("/clock", rec + 90_000, clock(clock=store.types["builtin_interfaces/msg/Time"](
                        sec=kk * DT_NS // 10**9, nanosec=kk * DT_NS % 10**9)))
                    count += 1
    elapsed = time.perf_counter() - t0
    size = sum(p.stat().st_size for p in path.iterdir())
    return {"ticks": n, "messages": count, "write_s": elapsed, "write_msgs_per_s": count / elapsed,
            "bag_MB": size / 1e6}


def _peak_rss_mb() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def _roundtrip(path: str, mode: str, trace: bool) -> dict:
    """One replay in this fresh process; the imports and the typestore come before the clock."""
    from aero_rig_nodes.analysis import (aero_metrics, find_segments, grip_metrics, h1_bode, record_from_bag_arrays,
                                         ride_metrics, write_report)
    from aero_rig_nodes.bagio import BagReader, rig_typestore
    from aero_rig_nodes.records import load_input
    from aero_rig_nodes.physics import RigParams

    rig_typestore()
    rig = RigParams.paper()
    base = _peak_rss_mb()
    if trace:
        tracemalloc.start()
    t0 = time.perf_counter()
    if mode == "arrays":  # every column of every message, then the record (the simple way)
        with BagReader(path) as bag:
            arrays = bag.arrays(list(ANALYSED))
        record = record_from_bag_arrays(arrays, rig, path)
    else:
        record = load_input(path, rig)
    read_s = time.perf_counter() - t0
    messages = sum(record.meta["messages"].values())  # read from the analysed topics
    t1 = time.perf_counter()
    segments = find_segments(record.time_s, record["road_m"])
    metrics = {"ride": ride_metrics(record).as_dict(), "grip": grip_metrics(record, rig).as_dict(),
               "aero": aero_metrics(record).as_dict()}
    bodes = {ch: h1_bode(record["road_m"], record[ch], record.rate_hz) for ch in ("sprung_m", "unsprung_m")}
    if mode == "report":
        out = Path(path).parent / "report"
        write_report([record], out, ["class_C_road"], rig)
    analyse_s = time.perf_counter() - t1
    result = {"mode": mode, "ticks": len(record), "messages": messages, "read_s": read_s,
              "msgs_per_s": messages / read_s, "analyse_s": analyse_s, "total_s": read_s + analyse_s,
              "record_MB": (record.time_s.nbytes + sum(c.nbytes for c in record.channels.values())) / 1e6,
              "peak_rss_MB": _peak_rss_mb(), "start_rss_MB": base, "segments": len(segments),
              "tire_load_rms_N": metrics["grip"]["load_variation_rms_N"],
              "h1_bins": len(bodes["sprung_m"])}
    if trace:
        result["tracemalloc_peak_MB"] = tracemalloc.get_traced_memory()[1] / 1e6
    return result


def _child(path: Path, mode: str, trace: bool) -> dict:
    proc = subprocess.run([sys.executable, __file__, "--child", str(path), mode, "1" if trace else "0"],
                          capture_output=True, text=True)
    if proc.returncode:
        raise SystemExit(f"round-trip subprocess failed:\n{proc.stderr}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=10.0)
    parser.add_argument("--compression", choices=("zstd", "none"), default="zstd")
    parser.add_argument("--report", action="store_true", help="also write the full report (plots, markdown)")
    parser.add_argument("--keep", type=Path, help="write the bag here and keep it")
    parser.add_argument("--child", nargs=3, metavar=("PATH", "MODE", "TRACE"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        path, mode, trace = args.child
        print(json.dumps(_roundtrip(path, mode, trace == "1")))
        return 0
    with tempfile.TemporaryDirectory(prefix="bench_analysis_") as tmp:
        path = args.keep or Path(tmp) / "rig_run"
        print(f"writing {args.minutes:g} min at {RATE_HZ} Hz ({args.compression}) to {path} ...", flush=True)
        wrote = write_bag(path, args.minutes, args.compression)
        print(f"  {wrote['messages']} messages ({wrote['ticks']} ticks), {wrote['bag_MB']:.1f} MB on disk, "
              f"{wrote['write_msgs_per_s'] / 1e3:.0f} k msgs/s written")
        modes = ["batches"] + (["report"] if args.report else []) + ["arrays"]
        for mode in modes:
            fast, traced = _child(path, mode, False), _child(path, mode, True)
            label = {"batches": "streamed (rig_report)", "report": "streamed + report", "arrays": "arrays()"}[mode]
            print(f"  {label:22s}: read {fast['messages']} msgs in {fast['read_s']:.2f} s = "
                  f"{fast['msgs_per_s'] / 1e3:.0f} k msgs/s; analysis {fast['analyse_s']:.2f} s; "
                  f"round trip {fast['total_s']:.2f} s")
            print(f"  {'':22s}  record {fast['record_MB']:.0f} MB; peak RSS {fast['peak_rss_MB']:.0f} MB "
                  f"(+{fast['peak_rss_MB'] - fast['start_rss_MB']:.0f} MB over {fast['start_rss_MB']:.0f} MB after "
                  f"imports, {1e6 * (fast['peak_rss_MB'] - fast['start_rss_MB']) / fast['ticks']:.0f} B/tick); "
                  f"tracemalloc peak {traced['tracemalloc_peak_MB']:.0f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
